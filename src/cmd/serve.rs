//! `graspdb serve --store DIR [--service NAME] [--wait spin|block|hybrid]`: the iceoryx2 query
//! server over the current store generation, reloading when a new generation appears.

use crate::store_args::StoreDir;
use anyhow::Context;
use graspdb_client::WaitMode;
use graspdb_query::source::{build_index, spawn_reloader, SourceIdentity, StoreSource};
use graspdb_query::{QueryServer, ServerOptions};
use graspdb_store::{Store, StoreError};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    store: StoreDir,
    /// iceoryx2 service name of the endpoint.
    #[arg(long, default_value = graspdb_client::service::DEFAULT_SERVICE)]
    service: String,
    /// How the server waits for requests. `hybrid` (the default): spins for 0.5 ms after
    /// each request, then sleeps until a client wakes it; spin latency (a few µs) while a
    /// robot is asking, no CPU while it is not, and the first request after a pause pays one
    /// wake-up (tens of µs). `spin`: always polls, the lowest latency, but one core is busy for
    /// as long as the server runs (it yields between polls when idle, so other work still
    /// runs). `block`: always sleeps between requests, no CPU while idle, every request pays
    /// a wake-up on each side (tens of µs).
    #[arg(long, default_value = "hybrid")]
    wait: WaitMode,
    /// How often the store's CURRENT pointer is polled for a new generation (ms).
    #[arg(long, default_value_t = 200)]
    poll_ms: u64,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    // A store that is missing or of another schema version is refused up front, with the
    // store's own message; an existing store with no finished build yet is served as
    // "not ready" until its first generation appears.
    // One server per service name: a second one is refused, naming the store the first serves.
    let _owner = match graspdb_query::owner::ServiceOwner::claim(&args.service, &args.store.dir) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("graspdb serve: {e}");
            return Ok(ExitCode::FAILURE);
        }
    };
    let source = StoreSource::new(&args.store.dir);
    let (index, generation) = match Store::open(&args.store.dir) {
        Ok(store) => {
            let ix = build_index(&source)
                .with_context(|| format!("loading the store {}", args.store.dir.display()))?;
            let identity = SourceIdentity {
                store: store.store_id().0,
                generation: ix.generation(),
            };
            (Some(Arc::new(ix)), Some(identity))
        }
        Err(StoreError::NoGeneration { .. }) => {
            eprintln!(
                "graspdb serve: {} has no finished build yet; answering \"not ready\" until one appears",
                args.store.dir.display()
            );
            (None, None)
        }
        Err(e) => {
            eprintln!(
                "graspdb serve: cannot serve {}: {e}",
                args.store.dir.display()
            );
            return Ok(ExitCode::FAILURE);
        }
    };
    let grasps = index.as_ref().map_or(0, |ix| ix.len());
    let mut server = QueryServer::new(
        ServerOptions {
            service: args.service.clone(),
            wait: args.wait,
            ..ServerOptions::default()
        },
        index,
    )
    .context("starting the iceoryx2 server")?;
    let stop = Arc::new(AtomicBool::new(false));
    let _reloader = spawn_reloader(
        source.clone(),
        generation,
        Duration::from_millis(args.poll_ms.max(1)),
        server.reload_channel(),
        stop.clone(),
    )
    .context("starting the reload thread")?;
    // SIGINT / SIGTERM set `stop`; the loop then returns within one wait tick and the server's
    // ports and node are dropped below, which removes the service's shared memory once no
    // client holds it any more.
    let (termination, _signals) =
        graspdb_query::shutdown::watch_termination(stop.clone(), Duration::from_millis(20))
            .context("installing the SIGINT/SIGTERM handler")?;
    eprintln!(
        "graspdb serve: {grasps} grasps of generation {} on `{}` (wait: {})",
        generation.map_or("-".to_string(), |g| g.generation.to_string()),
        args.service,
        args.wait
    );
    let served = server.run(&stop);
    stop.store(true, Ordering::Relaxed);
    let stats = server.stats();
    drop(server);
    served.context("serving")?;
    eprintln!(
        "graspdb serve: stopped by {} after {} requests ({} reloads); `{}` closed",
        termination.signal().unwrap_or("request"),
        stats.answered,
        stats.reloads,
        args.service
    );
    Ok(ExitCode::SUCCESS)
}
