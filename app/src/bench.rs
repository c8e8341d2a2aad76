//! `graspdb bench query` without flags or printing: the iceoryx2 service in each wait mode
//! beside the Unix-socket baseline in both disciplines, the same requests and index, for each
//! client count, and which socket discipline each iceoryx2 mode is compared with.

use graspdb_client::WaitMode;
use graspdb_query::bench::{self, BenchError, IceoryxStats, LatencyStats, Reload, Tuning, Window};
use graspdb_query::index::IndexError;
use graspdb_query::source::{build_index, IndexSource, SourceError, StoreSource};
use graspdb_query::uds::UdsWait;
use graspdb_query::GraspIndex;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// A server and a client wait mode, written `MODE` (both) or `SERVER/CLIENT`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModePair(pub WaitMode, pub WaitMode);

impl std::str::FromStr for ModePair {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.split_once('/') {
            Some((a, b)) => Ok(ModePair(a.parse()?, b.parse()?)),
            None => {
                let m: WaitMode = s.parse()?;
                Ok(ModePair(m, m))
            }
        }
    }
}

impl std::fmt::Display for ModePair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.0 == self.1 {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{}/{}", self.0, self.1)
        }
    }
}

/// What to index: a store, or a generated index of `objects` × 200 grasps.
pub enum BenchIndex {
    Store(PathBuf),
    Synthetic { objects: usize },
}

/// One `bench query` run.
pub struct QueryBenchOptions {
    pub index: BenchIndex,
    pub clients: Vec<usize>,
    pub modes: Vec<ModePair>,
    /// Measured time per run, after 0.5 s of warm-up.
    pub seconds: f64,
    pub tuning: Tuning,
    /// Reload the index every this many seconds during each iceoryx2 run.
    pub reload_every: Option<f64>,
}

/// The runs of one client count.
pub struct ClientCountRuns {
    pub clients: usize,
    pub iceoryx2: Vec<(ModePair, IceoryxStats)>,
    pub uds_busy_poll: LatencyStats,
    pub uds_blocking: LatencyStats,
}

impl ClientCountRuns {
    /// The socket discipline an iceoryx2 mode is compared with: spin against busy-polling
    /// non-blocking `recv`, every other mode against blocking `recv`.
    pub fn counterpart(&self, mode: ModePair) -> (UdsWait, &LatencyStats) {
        if mode.0 == WaitMode::Spin && mode.1 == WaitMode::Spin {
            (UdsWait::BusyPoll, &self.uds_busy_poll)
        } else {
            (UdsWait::Blocking, &self.uds_blocking)
        }
    }

    /// The iceoryx2 mode with the lowest p99.
    pub fn best(&self) -> Option<(ModePair, &LatencyStats)> {
        self.iceoryx2
            .iter()
            .min_by(|a, b| a.1.all.p99_us.total_cmp(&b.1.all.p99_us))
            .map(|(m, r)| (*m, &r.all))
    }
}

/// The whole run: what was queried and the runs per client count.
pub struct QueryBenchReport {
    pub request_kinds: usize,
    pub grasps: usize,
    pub runs: Vec<ClientCountRuns>,
}

#[derive(Debug, thiserror::Error)]
pub enum QueryBenchError {
    #[error("--modes: give at least one mode")]
    NoModes,
    #[error("building the synthetic index: {0}")]
    Synthetic(#[source] IndexError),
    #[error("loading the store {}: {source}", dir.display())]
    Store {
        dir: PathBuf,
        #[source]
        source: SourceError,
    },
    #[error("the store holds no grasps to query")]
    NothingToQuery,
    #[error(transparent)]
    Bench(#[from] BenchError),
}

/// Grasps per synthetic object, and the generator's seed.
const SYNTHETIC_GRASPS: usize = 200;
const SYNTHETIC_SEED: u64 = 7;

pub fn run_query_bench(o: &QueryBenchOptions) -> Result<QueryBenchReport, QueryBenchError> {
    if o.modes.is_empty() {
        return Err(QueryBenchError::NoModes);
    }
    let index = match &o.index {
        BenchIndex::Synthetic { objects } => GraspIndex::build(bench::synthetic_input(
            (*objects).max(1),
            SYNTHETIC_GRASPS,
            SYNTHETIC_SEED,
        ))
        .map_err(QueryBenchError::Synthetic)?,
        BenchIndex::Store(dir) => {
            build_index(&StoreSource::new(dir)).map_err(|source| QueryBenchError::Store {
                dir: dir.clone(),
                source,
            })?
        }
    };
    let index = Arc::new(index);
    let requests = bench::bench_requests(&index);
    if requests.is_empty() {
        return Err(QueryBenchError::NothingToQuery);
    }
    let window = |clients| Window {
        clients,
        warmup: Duration::from_millis(500),
        duration: Duration::from_secs_f64(o.seconds.max(0.1)),
    };
    let reload = |every: f64| -> Reload {
        let source: Box<dyn IndexSource> = match &o.index {
            BenchIndex::Store(dir) => Box::new(StoreSource::new(dir)),
            BenchIndex::Synthetic { objects } => Box::new(bench::SyntheticSource::new(
                (*objects).max(1),
                SYNTHETIC_GRASPS,
                SYNTHETIC_SEED,
            )),
        };
        Reload {
            source,
            every: Duration::from_secs_f64(every.max(0.01)),
        }
    };
    let pid = std::process::id();
    let mut runs = Vec::new();
    for (i, &clients) in o.clients.iter().enumerate() {
        let clients = clients.max(1);
        let service = |tag: &str| format!("graspdb/bench/{pid}/{i}/{tag}");
        let mut iceoryx2 = Vec::new();
        for &mode in &o.modes {
            let r = bench::run_iceoryx_with(
                index.clone(),
                &service(&mode.to_string().replace('/', "-")),
                &requests,
                (mode.0, mode.1),
                o.tuning,
                o.reload_every.map(reload),
                window(clients),
            )?;
            iceoryx2.push((mode, r));
        }
        let socket =
            |tag: &str| std::env::temp_dir().join(format!("graspdb-bench-{pid}-{i}-{tag}.sock"));
        let uds = |tag: &str, wait: UdsWait| {
            bench::run_uds_with(
                index.clone(),
                &socket(tag),
                &requests,
                wait,
                window(clients),
            )
        };
        runs.push(ClientCountRuns {
            clients,
            iceoryx2,
            uds_busy_poll: uds("poll", UdsWait::BusyPoll)?,
            uds_blocking: uds("block", UdsWait::Blocking)?,
        });
    }
    Ok(QueryBenchReport {
        request_kinds: requests.len(),
        grasps: index.len(),
        runs,
    })
}
