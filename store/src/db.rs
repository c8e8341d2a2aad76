//! Opening a generation's sled database.

use crate::StoreError;
use std::path::Path;
use std::time::{Duration, Instant};

/// How long to wait for another process to release a generation (sled locks its files
/// exclusively; readers hold them only while loading a snapshot).
const LOCK_WAIT: Duration = Duration::from_secs(20);

fn is_lock_error(e: &sled::Error) -> bool {
    matches!(e, sled::Error::Io(io) if io.to_string().contains("could not acquire lock"))
}

/// Opens the sled database at `path`, retrying while another process holds its lock.
/// `path` must exist unless `create` is set (sled would silently create an empty one).
pub(crate) fn open(path: &Path, create: bool) -> Result<sled::Db, StoreError> {
    if !create && !path.is_dir() {
        return Err(StoreError::BadPointer {
            path: path.to_path_buf(),
            reason: "the generation directory it names does not exist".to_string(),
        });
    }
    let start = Instant::now();
    let mut wait = Duration::from_millis(5);
    loop {
        let config = sled::Config::new()
            .path(path)
            .cache_capacity(64 * 1024 * 1024)
            .flush_every_ms(None);
        match config.open() {
            Ok(db) => return Ok(db),
            Err(e) if is_lock_error(&e) && start.elapsed() < LOCK_WAIT => {
                std::thread::sleep(wait);
                wait = (wait * 2).min(Duration::from_millis(40));
            }
            Err(e) => return Err(StoreError::sled(path, e)),
        }
    }
}
