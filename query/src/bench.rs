//! Latency measurement for `graspdb bench query` and `examples/robot_loop.rs`: the same
//! requests through iceoryx2 and through the UDS baseline, from N client threads at once, with
//! percentiles over every round trip after a warm-up.
//!
//! Clients are threads of one process, each with its own iceoryx2 node and ports; the round
//! trip crosses shared memory exactly as between processes.

use crate::index::{GraspIndex, GraspSet, IndexInput, ObjectInfo};
use crate::server::{QueryServer, ServerOptions};
use crate::source::{build_index, IndexSource, SourceError};
use crate::uds::{UdsClient, UdsServer, UdsWait};
use graspdb_client::WaitMode;
use graspdb_client::{ClientOptions, QueryClient};
use graspdb_schema::hand::{ContactZone, HandModel, Joint, Link, Preshape};
use graspdb_schema::ipc::{self, QueryRequest, Status, FLAG_APPROACH_CONE, FLAG_STABLE_ONLY};
use graspdb_schema::{Contact, Grasp, Pose};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

/// Percentiles of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LatencyStats {
    pub clients: usize,
    pub samples: usize,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
    /// Round trips per second, all clients together.
    pub qps: f64,
}

/// A failure of a benchmark run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("server: {0}")]
    Server(#[from] crate::server::ServerError),
    #[error("client: {0}")]
    Client(#[from] graspdb_client::ClientError),
    #[error("uds: {0}")]
    Uds(#[from] crate::uds::UdsError),
    #[error("the index has no (object, hand) pair with grasps to query")]
    NothingToQuery,
    #[error("reply {status:?} to a benchmark request (object `{object}`)")]
    BadReply {
        object: String,
        status: Option<Status>,
    },
    #[error("a benchmark thread failed: {0}")]
    Thread(String),
}

/// Nearest-rank percentile of sorted nanosecond samples, in µs.
pub fn percentile_us(sorted_ns: &[u64], p: f64) -> f64 {
    if sorted_ns.is_empty() {
        return f64::NAN;
    }
    // The small slack keeps float error (0.999 · 1000 = 999.000…1) from skipping a rank.
    let rank = ((p / 100.0) * sorted_ns.len() as f64 - 1e-9).ceil() as usize;
    let i = rank.clamp(1, sorted_ns.len()) - 1;
    sorted_ns.get(i).map_or(f64::NAN, |&v| v as f64 / 1000.0)
}

/// Statistics of a set of round-trip samples taken over `elapsed` by `clients` clients.
pub fn stats(mut samples_ns: Vec<u64>, clients: usize, elapsed: Duration) -> LatencyStats {
    samples_ns.sort_unstable();
    LatencyStats {
        clients,
        samples: samples_ns.len(),
        p50_us: percentile_us(&samples_ns, 50.0),
        p99_us: percentile_us(&samples_ns, 99.0),
        p999_us: percentile_us(&samples_ns, 99.9),
        max_us: samples_ns.last().map_or(f64::NAN, |&v| v as f64 / 1000.0),
        qps: samples_ns.len() as f64 / elapsed.as_secs_f64().max(1e-9),
    }
}

/// The benchmark workload: for every (object, hand) pair of the index, k = 10, stable only,
/// ε ≥ 0, the object rotated 30° about z and shifted, and a 100° approach cone about the world
/// −z axis (grasps from above and the sides).
pub fn bench_requests(index: &GraspIndex) -> Vec<QueryRequest> {
    let mut out = Vec::new();
    let (s, c) = (15f32.to_radians().sin(), 15f32.to_radians().cos());
    for o in index.objects() {
        for h in index.hands() {
            let Some(mut r) = QueryRequest::new(0, &o.name, 10) else {
                continue;
            };
            let Some(hand) = ipc::write_name(&h.name) else {
                continue;
            };
            r.hand = hand;
            r.flags = FLAG_STABLE_ONLY | FLAG_APPROACH_CONE;
            r.min_epsilon = 0.0;
            r.object_translation = [0.4, -0.1, 0.8];
            r.object_rotation = [0.0, 0.0, s, c];
            r.approach_axis = [0.0, 0.0, -1.0];
            r.approach_max_angle = 100f32.to_radians();
            let q = crate::index::Query::new(&o.name);
            let known = index
                .select(&crate::index::Query {
                    hand: Some(&h.name),
                    ..q
                })
                .is_ok();
            if known {
                out.push(r);
            }
        }
    }
    out
}

/// How many clients, and how long to warm up and to measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub clients: usize,
    pub warmup: Duration,
    pub duration: Duration,
}

/// Spin budgets of the iceoryx2 peers (used by `hybrid`; `spin` and `block` ignore them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// How long a hybrid client spins for its reply before it blocks.
    pub client_spin: Duration,
    /// How long a hybrid server keeps spinning after its last request before it blocks.
    pub server_spin: Duration,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            client_spin: ClientOptions::default().hybrid_spin,
            server_spin: ServerOptions::default().hybrid_spin,
        }
    }
}

/// Hot reloads during a run: every `every`, a new index is loaded and built from `source` on
/// its own thread (as `graspdb serve`'s reload thread does) and swapped into the server.
pub struct Reload {
    pub source: Box<dyn IndexSource>,
    pub every: Duration,
}

/// Round trips that started during a reload (from the start of the new index's load and build
/// to 1 ms after it was handed to the server, which swaps at its next loop turn), and the
/// others, kept apart so the swap's cost is visible.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReloadStats {
    /// Reloads completed (index built and sent) during the measured window.
    pub reloads: usize,
    /// Index swaps the server made in the whole run.
    pub swaps: u64,
    /// Mean load + build time of one reload (ms).
    pub build_ms: f64,
    pub during: LatencyStats,
    pub outside: LatencyStats,
}

/// The result of one iceoryx2 run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IceoryxStats {
    pub all: LatencyStats,
    /// With [`Reload`] only.
    pub reload: Option<ReloadStats>,
}

/// Runs the iceoryx2 side: a server thread in `server_wait`, `window.clients` client threads in
/// `client_wait`, each cycling through `requests`.
pub fn run_iceoryx(
    index: Arc<GraspIndex>,
    service: &str,
    requests: &[QueryRequest],
    server_wait: WaitMode,
    client_wait: WaitMode,
    window: Window,
) -> Result<LatencyStats, BenchError> {
    run_iceoryx_with(
        index,
        service,
        requests,
        (server_wait, client_wait),
        Tuning::default(),
        None,
        window,
    )
    .map(|s| s.all)
}

/// [`run_iceoryx`] with explicit spin budgets and optional hot reloads.
pub fn run_iceoryx_with(
    index: Arc<GraspIndex>,
    service: &str,
    requests: &[QueryRequest],
    (server_wait, client_wait): (WaitMode, WaitMode),
    tuning: Tuning,
    reload: Option<Reload>,
    window: Window,
) -> Result<IceoryxStats, BenchError> {
    if requests.is_empty() {
        return Err(BenchError::NothingToQuery);
    }
    let stop = Arc::new(AtomicBool::new(false));
    let options = ServerOptions {
        service: service.to_string(),
        wait: server_wait,
        hybrid_spin: tuning.server_spin,
        ..ServerOptions::default()
    };
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let server = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name("bench-server".into())
            .spawn(move || -> Result<u64, BenchError> {
                let mut s = QueryServer::new(options, Some(index))?;
                let updates = s.reload_channel();
                let _ = ready_tx.send(updates);
                s.run(&stop)?;
                Ok(s.stats().reloads)
            })
            .map_err(|e| BenchError::Thread(e.to_string()))?
    };
    let Ok(updates) = ready_rx.recv() else {
        return match server.join() {
            Ok(Err(e)) => Err(e),
            _ => Err(BenchError::Thread("server did not start".into())),
        };
    };
    let base = Instant::now();
    // Reload windows [start, end) in ns since `base`, and the build times.
    let reloader = match reload {
        None => None,
        Some(Reload { source, every }) => {
            let stop = stop.clone();
            let h = std::thread::Builder::new()
                .name("bench-reload".into())
                .spawn(move || -> Result<Vec<(u64, u64)>, BenchError> {
                    crate::source::lower_thread_priority();
                    let mut windows = Vec::new();
                    loop {
                        let wake = Instant::now() + every;
                        while Instant::now() < wake {
                            if stop.load(Ordering::Relaxed) {
                                return Ok(windows);
                            }
                            std::thread::sleep(Duration::from_millis(5));
                        }
                        let t0 = base.elapsed().as_nanos() as u64;
                        let ix = build_index(source.as_ref())
                            .map_err(|e| BenchError::Thread(format!("reload: {e}")))?;
                        if updates.send(Arc::new(ix)).is_err() {
                            return Ok(windows);
                        }
                        let t1 = base.elapsed().as_nanos() as u64;
                        windows.push((t0, t1));
                    }
                })
                .map_err(|e| BenchError::Thread(e.to_string()))?;
            Some(h)
        }
    };
    let result = client_threads(window, base, |_| {
        let mut c = QueryClient::connect_with(
            service,
            ClientOptions {
                wait: client_wait,
                hybrid_spin: tuning.client_spin,
                ..ClientOptions::default()
            },
        )?;
        let mut next = in_turn(requests);
        Ok(move |id: u64| -> Result<(), BenchError> {
            let r = next(id);
            let reply = c.query(&r)?;
            expect_ok(&r, reply.status)?;
            std::hint::black_box(reply.grasps().first().map(|g| g.epsilon));
            Ok(())
        })
    });
    stop.store(true, Ordering::Relaxed);
    let windows = match reloader {
        Some(h) => Some(
            h.join()
                .map_err(|_| BenchError::Thread("reload thread panicked".into()))??,
        ),
        None => None,
    };
    let swaps = server
        .join()
        .map_err(|_| BenchError::Thread("server panicked".into()))?;
    let samples = result?;
    let swaps = swaps?;
    let clients = window.clients;
    let reload = windows.map(|w| split_by_reload(&samples, &w, clients, window, swaps));
    let all = stats(
        samples.into_iter().map(|(_, d)| d).collect(),
        clients,
        window.duration,
    );
    Ok(IceoryxStats { all, reload })
}

/// Splits timed samples `(start ns, duration ns)` into those that started within a reload
/// window (widened by 1 ms after the hand-over, for the server's swap) and the rest.
fn split_by_reload(
    samples: &[(u64, u64)],
    windows: &[(u64, u64)],
    clients: usize,
    window: Window,
    swaps: u64,
) -> ReloadStats {
    const SWAP_MARGIN_NS: u64 = 1_000_000;
    let measured_from = window.warmup.as_nanos() as u64;
    let in_window = |t: u64| {
        windows
            .iter()
            .any(|&(a, b)| t >= a && t < b + SWAP_MARGIN_NS)
    };
    let (mut during, mut outside) = (Vec::new(), Vec::new());
    for &(t, d) in samples {
        if in_window(t) {
            during.push(d);
        } else {
            outside.push(d);
        }
    }
    let counted: Vec<_> = windows
        .iter()
        .filter(|&&(a, _)| a >= measured_from)
        .collect();
    let total_ns: u64 = windows.iter().map(|&(a, b)| b - a + SWAP_MARGIN_NS).sum();
    let during_time = Duration::from_nanos(total_ns.max(1));
    let outside_time = window.duration.saturating_sub(during_time);
    ReloadStats {
        reloads: counted.len(),
        swaps,
        build_ms: if windows.is_empty() {
            f64::NAN
        } else {
            windows.iter().map(|&(a, b)| (b - a) as f64).sum::<f64>() / windows.len() as f64 / 1e6
        },
        during: stats(during, clients, during_time),
        outside: stats(outside, clients, outside_time),
    }
}

/// Runs the UDS side with blocking reads: a socket server, `clients` client threads, same
/// requests.
pub fn run_uds(
    index: Arc<GraspIndex>,
    socket: &Path,
    requests: &[QueryRequest],
    window: Window,
) -> Result<LatencyStats, BenchError> {
    run_uds_with(index, socket, requests, UdsWait::Blocking, window)
}

/// [`run_uds`] in the given wait discipline (both server and clients).
pub fn run_uds_with(
    index: Arc<GraspIndex>,
    socket: &Path,
    requests: &[QueryRequest],
    wait: UdsWait,
    window: Window,
) -> Result<LatencyStats, BenchError> {
    if requests.is_empty() {
        return Err(BenchError::NothingToQuery);
    }
    let server = UdsServer::start_with(socket, index, wait)?;
    let result = client_threads(window, Instant::now(), |_| {
        let mut c = UdsClient::connect_with(server.path(), wait)?;
        let mut next = in_turn(requests);
        Ok(move |id: u64| -> Result<(), BenchError> {
            let r = next(id);
            let reply = c.query(&r)?;
            expect_ok(&r, reply.status)?;
            std::hint::black_box(reply.grasps.first().map(|g| g.epsilon));
            Ok(())
        })
    });
    drop(server);
    let samples = result?;
    Ok(stats(
        samples.into_iter().map(|(_, d)| d).collect(),
        window.clients,
        window.duration,
    ))
}

/// The bench's requests in turn (each client cycles through them all), each with the round
/// trip's id. `requests` is not empty (the runs refuse that first).
fn in_turn(requests: &[QueryRequest]) -> impl FnMut(u64) -> QueryRequest {
    let reqs = requests.to_vec();
    let mut i = 0usize;
    move |id| {
        let mut r = reqs[i % reqs.len()];
        i += 1;
        r.request_id = id;
        r
    }
}

/// `Ok` for a reply status `ok`, else the error naming the request's object: the bench only
/// sends requests the index answers, so any other status is a fault.
fn expect_ok(r: &QueryRequest, status: u32) -> Result<(), BenchError> {
    match Status::from_code(status) {
        Some(Status::Ok) => Ok(()),
        status => Err(BenchError::BadReply {
            object: ipc::read_name(&r.object).unwrap_or("?").to_string(),
            status,
        }),
    }
}

/// Starts `clients` threads, each making its round-trip closure and calling it in a loop;
/// returns every measured round trip as (start, duration) in ns, the start counted from `base`.
fn client_threads<F, Q>(
    window: Window,
    base: Instant,
    make: F,
) -> Result<Vec<(u64, u64)>, BenchError>
where
    F: Fn(usize) -> Result<Q, BenchError> + Sync,
    Q: FnMut(u64) -> Result<(), BenchError>,
{
    let Window {
        clients,
        warmup,
        duration,
    } = window;
    let barrier = Barrier::new(clients);
    let results: Vec<Result<Vec<(u64, u64)>, BenchError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..clients)
            .map(|ci| {
                let (make, barrier) = (&make, &barrier);
                scope.spawn(move || -> Result<Vec<(u64, u64)>, BenchError> {
                    let made = make(ci);
                    barrier.wait();
                    let mut round_trip = made?;
                    let mut samples = Vec::with_capacity(1 << 20);
                    let start = Instant::now();
                    let mut id = (ci as u64) << 48;
                    loop {
                        let t0 = Instant::now();
                        let since = t0 - start;
                        if since > warmup + duration {
                            break;
                        }
                        id += 1;
                        round_trip(id)?;
                        if since >= warmup {
                            samples.push((
                                (t0 - base).as_nanos() as u64,
                                t0.elapsed().as_nanos() as u64,
                            ));
                        }
                    }
                    Ok(samples)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(BenchError::Thread("client panicked".into())))
            })
            .collect()
    });
    let mut all = Vec::new();
    for r in results {
        all.extend(r?);
    }
    Ok(all)
}

/// An [`IndexSource`] over a generated input (see [`synthetic_input`]), for reload benchmarks
/// without a store: every load is a new generation with the same grasps.
pub struct SyntheticSource {
    pub objects: usize,
    pub grasps_per_set: usize,
    pub seed: u64,
    generation: std::sync::atomic::AtomicU64,
}

impl SyntheticSource {
    pub fn new(objects: usize, grasps_per_set: usize, seed: u64) -> SyntheticSource {
        SyntheticSource {
            objects,
            grasps_per_set,
            seed,
            generation: std::sync::atomic::AtomicU64::new(1),
        }
    }
}

impl IndexSource for SyntheticSource {
    fn current_generation(&self) -> Result<Option<u64>, SourceError> {
        Ok(Some(self.generation.load(Ordering::Relaxed)))
    }

    fn load(&self) -> Result<IndexInput, SourceError> {
        let mut input = synthetic_input(self.objects, self.grasps_per_set, self.seed);
        input.generation = self.generation.fetch_add(1, Ordering::Relaxed) + 1;
        Ok(input)
    }
}

/// A deterministic pseudo-random generator (SplitMix64) for the synthetic workload.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic store generation for benchmarking the service without a build: a 5-finger hand
/// with 4 revolute joints per finger (20 joints, like the SAH's joint count with couplings
/// listed), 4 preshapes, and `grasps_per_set` grasps per object with random poses, joint values
/// and qualities (about 70 % stable). It exercises the same index and reply code as a real store;
/// only the grasp values are not physical. `graspdb bench query --store` uses a real store.
pub fn synthetic_input(objects: usize, grasps_per_set: usize, seed: u64) -> IndexInput {
    let mut rng = SplitMix(seed);
    let mut links = vec![Link {
        name: "palm".into(),
        bodies: vec![],
    }];
    let mut joints = Vec::new();
    for f in 0..5 {
        let mut parent = "palm".to_string();
        for j in 0..4 {
            let child = format!("f{f}l{j}");
            links.push(Link {
                name: child.clone(),
                bodies: vec![],
            });
            joints.push(Joint {
                name: format!("f{f}j{j}"),
                kind: graspdb_schema::JointType::Revolute,
                parent: parent.clone(),
                child: child.clone(),
                origin: Pose {
                    translation: [0.02 * f as f64, 0.0, 0.04],
                    rotation: [0.0, 0.0, 0.0, 1.0],
                },
                axis: if j == 0 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 1.0, 0.0]
                },
                limits: [-0.3, 1.6],
                mimic: None,
            });
            parent = child;
        }
    }
    let preshapes: Vec<Preshape> = ["cylindrical", "spherical", "pinch", "hook"]
        .iter()
        .map(|n| Preshape {
            name: (*n).into(),
            description: String::new(),
            joints: BTreeMap::new(),
        })
        .collect();
    let hand = HandModel {
        name: "synthetic".into(),
        description: "benchmark hand".into(),
        root: "palm".into(),
        links,
        joints,
        fingers: vec![],
        preshapes,
        contact_zone: ContactZone {
            link: "f2l2".into(),
            point: [0.0; 3],
            palmar: [0.0, 0.0, -1.0],
        },
        self_collision: Default::default(),
    };
    let mut objs = Vec::new();
    let mut sets = Vec::new();
    for o in 0..objects {
        let name = format!("object_{o:03}");
        objs.push(ObjectInfo {
            name: name.clone(),
            object_scale: 1.0,
        });
        let grasps = (0..grasps_per_set)
            .map(|i| {
                // Uniform random unit quaternion (Shoemake).
                let (u1, u2, u3) = (
                    rng.range(0.0, 1.0),
                    rng.range(0.0, std::f64::consts::TAU),
                    rng.range(0.0, std::f64::consts::TAU),
                );
                let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
                let rotation = [a * u2.sin(), a * u2.cos(), b * u3.sin(), b * u3.cos()];
                let epsilon = rng.range(-0.05, 0.12);
                Grasp {
                    preshape: hand.preshapes[i % 4].name.clone(),
                    placement_rank: (i / 4) as u32,
                    sample: i as u32,
                    pose: Pose {
                        translation: [
                            rng.range(-0.1, 0.1),
                            rng.range(-0.1, 0.1),
                            rng.range(-0.1, 0.1),
                        ],
                        rotation,
                    },
                    joints: (0..20).map(|_| rng.range(0.0, 1.5)).collect(),
                    dissimilarity: rng.range(0.0, 40.0),
                    epsilon,
                    stable: epsilon > 0.0,
                    contacts: (0..(3 + i % 5))
                        .map(|_| Contact {
                            point: [0.0; 3],
                            normal: [0.0, 0.0, 1.0],
                            link: 0,
                        })
                        .collect(),
                    bodies: vec![],
                }
            })
            .collect();
        sets.push(GraspSet {
            object: name,
            hand: hand.name.clone(),
            grasps,
        });
    }
    IndexInput {
        generation: 1,
        store_id: [0; 16],
        hands: vec![hand],
        objects: objs,
        sets,
        damaged: vec![],
        damaged_hands: vec![],
        damaged_objects: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<u64> = (1..=1000).map(|i| i * 1000).collect();
        assert_eq!(percentile_us(&v, 50.0), 500.0);
        assert_eq!(percentile_us(&v, 99.0), 990.0);
        assert_eq!(percentile_us(&v, 99.9), 999.0);
        assert_eq!(percentile_us(&v, 100.0), 1000.0);
        assert!(percentile_us(&[], 50.0).is_nan());
    }

    #[test]
    fn samples_are_split_by_reload_window_with_the_swap_margin() {
        let ms = 1_000_000u64;
        // Windows at [10, 12) ms and [30, 31) ms, each widened by 1 ms for the swap.
        let windows = [(10 * ms, 12 * ms), (30 * ms, 31 * ms)];
        let samples: Vec<(u64, u64)> = (0..40).map(|i| (i * ms, 1000 + i)).collect();
        let w = Window {
            clients: 1,
            warmup: Duration::ZERO,
            duration: Duration::from_millis(40),
        };
        let r = split_by_reload(&samples, &windows, 1, w, 2);
        // Started at 10, 11, 12 ms (12 < 12 + 1) and 30, 31 ms.
        assert_eq!(r.during.samples, 5);
        assert_eq!(r.outside.samples, 35);
        assert_eq!(r.reloads, 2);
        assert_eq!(r.swaps, 2);
        assert!((r.build_ms - 1.5).abs() < 1e-12);
        assert_eq!(r.during.max_us, (1000.0 + 31.0) / 1000.0);
    }

    #[test]
    fn synthetic_index_builds_and_every_request_is_answerable() {
        let ix = GraspIndex::build(synthetic_input(3, 200, 1)).unwrap();
        assert_eq!(ix.len(), 600);
        let reqs = bench_requests(&ix);
        assert_eq!(reqs.len(), 3);
        for r in &reqs {
            let mut out = graspdb_schema::ipc::QueryReply::empty(0, Status::Ok);
            crate::answer::answer(Some(&ix), r, &mut out);
            assert_eq!(out.status(), Some(Status::Ok));
            assert_eq!(out.count, 10);
            assert!(out
                .grasps()
                .iter()
                .all(|g| g.stable == 1 && g.epsilon >= 0.0));
        }
    }
}
