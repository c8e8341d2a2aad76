//! Progress of a build, reported through a trait so that the driver prints nothing: the CLI
//! draws a bar or log lines, library users and tests pass [`NoProgress`].

/// Receives the build's progress. Called from rayon workers, hence `Sync`.
pub trait Progress: Sync {
    /// The build is about to go through `total` objects (this shard's).
    fn start(&self, _total: u64) {}
    /// One object finished: `done` objects so far, `what` happened to `name` (`unchanged`,
    /// `N built`, `FAILED: reason`, ...).
    fn object_done(&self, _done: u64, _name: &str, _what: &str) {}
    /// A checkpoint generation was committed after `done` objects.
    fn checkpoint(&self, _generation: u64, _done: u64) {}
    /// Every object is done (the final commit follows).
    fn finish(&self) {}
}

/// Reports nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoProgress;

impl Progress for NoProgress {}
