//! Graceful shutdown on SIGINT / SIGTERM for processes that run a [`crate::QueryServer`].
//!
//! iceoryx2's `SignalHandler` (from `iceoryx2-bb-posix`, the layer iceoryx2 itself uses for
//! `SignalHandlingMode::HandleTerminationRequests`) records the last signal in an atomic from an
//! async-signal-safe handler. [`watch_termination`] installs that handler *before* it returns
//! (so a signal sent right after is never lost to the default disposition) and polls it on a
//! small thread, which sets the server loop's `stop` flag. The server loop itself never takes
//! the handler's lock: it only reads the flag it already reads, so spinning costs nothing more.
//! Every wait mode sees the flag within [`crate::server::STOP_CHECK`] (50 ms) at most.
//!
//! The library's nodes keep `SignalHandlingMode::Disabled` (see `service::node`); only a
//! binary that wants this behaviour (`graspdb serve`) calls [`watch_termination`].

use iceoryx2_bb_posix::signal::{NonFatalFetchableSignal, SignalHandler};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// Which termination signal stopped the process, once [`watch_termination`] has seen one.
#[derive(Debug, Clone, Default)]
pub struct Termination(Arc<AtomicI32>);

impl Termination {
    /// `Some("SIGINT")` / `Some("SIGTERM")` after the signal, `None` before.
    pub fn signal(&self) -> Option<&'static str> {
        match self.0.load(Ordering::Relaxed) {
            2 => Some("SIGINT"),
            15 => Some("SIGTERM"),
            _ => None,
        }
    }
}

/// Installs the SIGINT / SIGTERM handler now, then polls it every `poll` on a thread named
/// `graspdb-signals`; on a termination signal it sets `stop` and ends. The thread also ends
/// when `stop` is set by anyone else.
pub fn watch_termination(
    stop: Arc<AtomicBool>,
    poll: Duration,
) -> std::io::Result<(Termination, JoinHandle<()>)> {
    // The first call creates the handler instance, which registers the capturing handler
    // for every non-fatal signal; a signal that arrived before has the default effect.
    let _ = SignalHandler::last_signal();
    let seen = Termination::default();
    let flag = seen.0.clone();
    let handle = std::thread::Builder::new()
        .name("graspdb-signals".into())
        .spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                match SignalHandler::last_signal() {
                    Some(NonFatalFetchableSignal::Interrupt) => flag.store(2, Ordering::Relaxed),
                    Some(NonFatalFetchableSignal::Terminate) => flag.store(15, Ordering::Relaxed),
                    _ => {
                        std::thread::sleep(poll);
                        continue;
                    }
                }
                stop.store(true, Ordering::Relaxed);
                return;
            }
        })?;
    Ok((seen, handle))
}
