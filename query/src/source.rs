//! Where indexes come from, and the hot-reload thread.
//!
//! [`IndexSource`] is the small read interface the server needs from a store: a cheap
//! "which generation is current" and a full load. The reload thread polls the cheap call and,
//! when the generation changes, loads and builds the new index on its own thread and hands it
//! to the server loop over a channel (the server swaps the `Arc`; see `server`).

use crate::index::{GraspIndex, IndexInput};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// A failure to read the source; the message names the store and record at fault.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SourceError(pub String);

/// A readable grasp source (a store directory, or anything else).
pub trait IndexSource: Send + 'static {
    /// The current generation id, cheaply (no records read); `None` when there is none yet.
    fn current_generation(&self) -> Result<Option<u64>, SourceError>;
    /// Everything the index needs, from the current generation.
    fn load(&self) -> Result<IndexInput, SourceError>;
}

/// Loads and builds an index from a source.
pub fn build_index(source: &dyn IndexSource) -> Result<GraspIndex, SourceError> {
    let input = source.load()?;
    GraspIndex::build(input).map_err(|e| SourceError(e.to_string()))
}

/// Spawns the reload thread: every `interval` it compares the source's generation with the
/// last one sent (`initial`), and on a change builds the new index and sends it. A failed load
/// is logged and retried on the next change or tick; the server keeps serving the old index.
/// The thread ends when `stop` is set or the server side of the channel is gone.
pub fn spawn_reloader<S: IndexSource>(
    source: S,
    initial: Option<u64>,
    interval: Duration,
    updates: Sender<Arc<GraspIndex>>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name("graspdb-reload".into())
        .spawn(move || {
            let mut served = initial;
            let mut failed: Option<u64> = None;
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(interval);
                let current = match source.current_generation() {
                    Ok(g) => g,
                    Err(e) => {
                        tracing::warn!("reading the current generation: {e}");
                        continue;
                    }
                };
                if current.is_none() || current == served || current == failed {
                    continue;
                }
                match build_index(&source) {
                    Ok(ix) => {
                        let generation = ix.generation();
                        if updates.send(Arc::new(ix)).is_err() {
                            return;
                        }
                        served = Some(generation);
                        failed = None;
                    }
                    Err(e) => {
                        tracing::warn!("loading generation {current:?}: {e}");
                        failed = current;
                    }
                }
            }
        })
}
