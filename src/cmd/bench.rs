//! `graspdb bench query`: latency of the iceoryx2 service against the Unix-socket baseline,
//! the same requests and payload, in the same run, each iceoryx2 wait mode beside the socket
//! in the same wait discipline (spin against busy-poll, block and hybrid against blocking).

use crate::out::outln;
use graspdb_app::bench::{run_query_bench, BenchIndex, ModePair, QueryBenchOptions};
use graspdb_query::bench::{LatencyStats, ReloadStats, Tuning};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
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
    #[arg(long, value_delimiter = ',', default_value = "1,4,8")]
    clients: Vec<usize>,
    /// Measured seconds per run (after 0.5 s of warm-up).
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// iceoryx2 wait modes to run: `MODE` for both sides, or `SERVER/CLIENT` (for example
    /// `hybrid/block`). Each is compared with the socket in the same discipline: spin with
    /// UDS busy-polling non-blocking `recv`, every other mode with UDS blocking `recv`
    /// (`"pairs"` in the JSON).
    #[arg(long, value_delimiter = ',', default_value = "spin,block,hybrid")]
    modes: Vec<ModePair>,
    /// Hybrid clients spin this long for a reply before blocking (µs).
    #[arg(long)]
    client_spin_us: Option<u64>,
    /// Hybrid servers spin this long after the last request before blocking (µs).
    #[arg(long)]
    server_spin_us: Option<u64>,
    /// Reload the index (load + build, then swap, as `serve` does on a new generation) every
    /// this many seconds during each iceoryx2 run, and report the round trips that started
    /// during a reload apart from the others (`"reload"` in the JSON).
    #[arg(long)]
    reload_every: Option<f64>,
    /// Print JSON: `{"clients", "iceoryx2": {...}, "uds": {...}, "iceoryx2_MODE": {...},
    /// "uds_busy_poll": {...}, "uds_blocking": {...}, "pairs": [{"iceoryx2", "uds", "ratio_p50",
    /// "ratio_p99", "faster"}], ...}` (an array of those for several client counts).
    /// `"iceoryx2"` / `"uds"` are the best iceoryx2 mode by p99 and the socket in its
    /// discipline.
    #[arg(long)]
    json: bool,
}

fn stats_json(s: &LatencyStats, mode: &str) -> serde_json::Value {
    json!({"clients": s.clients, "p50_us": s.p50_us, "p99_us": s.p99_us, "p999_us": s.p999_us,
           "max_us": s.max_us, "qps": s.qps, "samples": s.samples, "mode": mode})
}

fn reload_json(r: &ReloadStats, every: f64) -> serde_json::Value {
    json!({
        "every_s": every,
        "reloads": r.reloads,
        "swaps": r.swaps,
        "build_ms": r.build_ms,
        "during": stats_json(&r.during, "during reload"),
        "outside": stats_json(&r.outside, "outside reload"),
        // The criterion: no request during a swap waits beyond the p99 of the others.
        "during_max_over_outside_p99": r.during.max_us / r.outside.p99_us,
    })
}

pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    let BenchCommand::Query(args) = cmd;
    let index = match (&args.store, args.synthetic) {
        (_, Some(n)) => BenchIndex::Synthetic { objects: n },
        (Some(dir), None) => BenchIndex::Store(dir.clone()),
        (None, None) => anyhow::bail!("give --store DIR or --synthetic N"),
    };
    let defaults = Tuning::default();
    let tuning = Tuning {
        client_spin: args
            .client_spin_us
            .map_or(defaults.client_spin, Duration::from_micros),
        server_spin: args
            .server_spin_us
            .map_or(defaults.server_spin, Duration::from_micros),
    };
    let report = run_query_bench(&QueryBenchOptions {
        index,
        clients: args.clients.clone(),
        modes: args.modes.clone(),
        seconds: args.seconds,
        tuning,
        reload_every: args.reload_every,
    })?;
    let mut results = Vec::new();
    for run in &report.runs {
        let clients = run.clients;
        let (uds_poll, uds_block) = (&run.uds_busy_poll, &run.uds_blocking);
        let runs = &run.iceoryx2;
        let counterpart = |mode: ModePair| run.counterpart(mode);
        let Some((best_mode, best)) = run.best() else {
            anyhow::bail!("no iceoryx2 run");
        };
        let (best_uds_wait, best_uds) = counterpart(best_mode);
        if args.json {
            let mut o = serde_json::Map::new();
            o.insert("clients".into(), json!(clients));
            o.insert("iceoryx2".into(), stats_json(best, &best_mode.to_string()));
            o.insert(
                "uds".into(),
                stats_json(best_uds, &best_uds_wait.to_string()),
            );
            o.insert("ratio_p50".into(), json!(best_uds.p50_us / best.p50_us));
            o.insert("ratio_p99".into(), json!(best_uds.p99_us / best.p99_us));
            o.insert("uds_busy_poll".into(), stats_json(uds_poll, "busy-poll"));
            o.insert("uds_blocking".into(), stats_json(uds_block, "blocking"));
            let mut pairs = Vec::new();
            for (mode, r) in runs {
                let (uw, u) = counterpart(*mode);
                let mut v = stats_json(&r.all, &mode.to_string());
                if let Some(m) = v.as_object_mut() {
                    m.insert("ratio_p50".into(), json!(u.p50_us / r.all.p50_us));
                    m.insert("ratio_p99".into(), json!(u.p99_us / r.all.p99_us));
                    m.insert("compared_with".into(), json!(format!("uds {uw}")));
                    if let (Some(rs), Some(every)) = (&r.reload, args.reload_every) {
                        m.insert("reload".into(), reload_json(rs, every));
                    }
                }
                o.insert(format!("iceoryx2_{mode}"), v);
                pairs.push(json!({
                    "iceoryx2": mode.to_string(),
                    "uds": uw.to_string(),
                    "ratio_p50": u.p50_us / r.all.p50_us,
                    "ratio_p99": u.p99_us / r.all.p99_us,
                    "faster": r.all.p50_us < u.p50_us && r.all.p99_us < u.p99_us,
                }));
            }
            o.insert("pairs".into(), json!(pairs));
            o.insert(
                "tuning".into(),
                json!({"client_spin_us": tuning.client_spin.as_secs_f64() * 1e6,
                       "server_spin_us": tuning.server_spin.as_secs_f64() * 1e6}),
            );
            o.insert(
                "workload".into(),
                json!({"request_kinds": report.request_kinds, "grasps": report.grasps, "k": 10,
                       "filters": "stable only, min ε 0, 100° approach cone, posed object"}),
            );
            results.push(serde_json::Value::Object(o));
        } else {
            outln!(
                "{clients} client(s), {} request kinds over {} grasps, k = 10 with filters:",
                report.request_kinds,
                report.grasps
            )?;
            let line = |name: &str, s: &LatencyStats| {
                outln!(
                    "  {name:<16} p50 {:>8.2} µs  p99 {:>8.2} µs  p99.9 {:>8.2} µs  max {:>9.1} µs  {:>9.0} q/s",
                    s.p50_us, s.p99_us, s.p999_us, s.max_us, s.qps
                )
            };
            for (mode, r) in runs {
                line(&format!("iceoryx2 {mode}"), &r.all)?;
                if let Some(rs) = &r.reload {
                    line("  during reload", &rs.during)?;
                    line("  outside reload", &rs.outside)?;
                    outln!(
                        "  {} reloads ({} swaps), {:.1} ms each to load and build",
                        rs.reloads,
                        rs.swaps,
                        rs.build_ms
                    )?;
                }
            }
            line("uds busy-poll", uds_poll)?;
            line("uds blocking", uds_block)?;
            for (mode, r) in runs {
                let (uw, u) = counterpart(*mode);
                outln!(
                    "  uds {uw} / iceoryx2 {mode}: p50 × {:.2}, p99 × {:.2}{}",
                    u.p50_us / r.all.p50_us,
                    u.p99_us / r.all.p99_us,
                    if r.all.p50_us < u.p50_us && r.all.p99_us < u.p99_us {
                        ""
                    } else {
                        "  (iceoryx2 not faster at both)"
                    }
                )?;
            }
        }
    }
    if args.json {
        let out = if results.len() == 1 {
            results.remove(0)
        } else {
            serde_json::Value::Array(results)
        };
        outln!("{}", serde_json::to_string_pretty(&out)?)?;
    }
    Ok(ExitCode::SUCCESS)
}
