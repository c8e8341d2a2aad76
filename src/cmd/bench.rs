//! `graspdb bench query`: latency of the iceoryx2 service against the Unix-socket baseline,
//! the same requests and payload, in the same run.

use anyhow::Context;
use graspdb_query::bench::{self, LatencyStats, Window};
use graspdb_query::source::{build_index, StoreSource};
use graspdb_query::{GraspIndex, WaitMode};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Latency of the iceoryx2 service against a Unix-socket baseline, side by side.
    Query(QueryArgs),
}

#[derive(clap::Args)]
pub struct QueryArgs {
    /// The store to serve (its every (object, hand) pair is queried in turn).
    #[arg(long, required_unless_present = "synthetic")]
    store: Option<PathBuf>,
    /// Benchmark a generated index of this many objects × 200 grasps instead of a store.
    #[arg(long, conflicts_with = "store")]
    synthetic: Option<usize>,
    /// Concurrent clients; a list runs each count in turn.
    #[arg(long, value_delimiter = ',', default_value = "1,4")]
    clients: Vec<usize>,
    /// Measured seconds per run (after 0.5 s of warm-up).
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Print JSON: `{"iceoryx2": {...}, "uds": {...}}` (an array of those for several client
    /// counts).
    #[arg(long)]
    json: bool,
}

fn stats_json(s: &LatencyStats, mode: &str) -> serde_json::Value {
    json!({"clients": s.clients, "p50_us": s.p50_us, "p99_us": s.p99_us, "p999_us": s.p999_us,
           "max_us": s.max_us, "qps": s.qps, "samples": s.samples, "mode": mode})
}

pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    let BenchCommand::Query(args) = cmd;
    let index = match (&args.store, args.synthetic) {
        (_, Some(n)) => GraspIndex::build(bench::synthetic_input(n.max(1), 200, 7))
            .context("building the synthetic index")?,
        (Some(dir), None) => build_index(&StoreSource::new(dir))
            .with_context(|| format!("loading the store {}", dir.display()))?,
        (None, None) => anyhow::bail!("give --store DIR or --synthetic N"),
    };
    let index = Arc::new(index);
    let requests = bench::bench_requests(&index);
    anyhow::ensure!(!requests.is_empty(), "the store holds no grasps to query");
    let window = |clients| Window {
        clients,
        warmup: Duration::from_millis(500),
        duration: Duration::from_secs_f64(args.seconds.max(0.1)),
    };
    let pid = std::process::id();
    let mut results = Vec::new();
    for (i, &clients) in args.clients.iter().enumerate() {
        let clients = clients.max(1);
        // Best mode of each transport: iceoryx2 both sides spinning, and spin-then-block
        // (hybrid) which is the better choice when clients outnumber cores; the socket blocks
        // in the kernel.
        let service = |tag: &str| format!("graspdb/bench/{pid}/{i}/{tag}");
        let spin = bench::run_iceoryx(
            index.clone(),
            &service("spin"),
            &requests,
            WaitMode::Spin,
            WaitMode::Spin,
            window(clients),
        )?;
        let hybrid = bench::run_iceoryx(
            index.clone(),
            &service("hybrid"),
            &requests,
            WaitMode::Hybrid,
            WaitMode::Hybrid,
            window(clients),
        )?;
        let socket = std::env::temp_dir().join(format!("graspdb-bench-{pid}-{i}.sock"));
        let uds = bench::run_uds(index.clone(), &socket, &requests, window(clients))?;
        let (best, mode) = if spin.p99_us <= hybrid.p99_us {
            (spin, "spin")
        } else {
            (hybrid, "hybrid")
        };
        if args.json {
            results.push(json!({
                "iceoryx2": stats_json(&best, mode),
                "iceoryx2_spin": stats_json(&spin, "spin"),
                "iceoryx2_hybrid": stats_json(&hybrid, "hybrid"),
                "uds": stats_json(&uds, "blocking"),
                "ratio_p50": uds.p50_us / best.p50_us,
                "ratio_p99": uds.p99_us / best.p99_us,
            }));
        } else {
            println!(
                "{clients} client(s), {} request kinds, k = 10 with filters:",
                requests.len()
            );
            for (name, s) in [
                ("iceoryx2 spin", &spin),
                ("iceoryx2 hybrid", &hybrid),
                ("uds (bincode)", &uds),
            ] {
                println!(
                    "  {name:<16} p50 {:>8.2} µs  p99 {:>8.2} µs  p99.9 {:>8.2} µs  max {:>9.1} µs  {:>9.0} q/s",
                    s.p50_us, s.p99_us, s.p999_us, s.max_us, s.qps
                );
            }
            println!(
                "  uds / iceoryx2 ({mode}): p50 × {:.1}, p99 × {:.1}",
                uds.p50_us / best.p50_us,
                uds.p99_us / best.p99_us
            );
        }
    }
    if args.json {
        let out = if results.len() == 1 {
            results.remove(0)
        } else {
            serde_json::Value::Array(results)
        };
        println!("{}", serde_json::to_string_pretty(&out)?);
    }
    Ok(ExitCode::SUCCESS)
}
