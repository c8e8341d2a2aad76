//! Locating the public test data in `../shared/data` beside the repository.
//!
//! Tests and benchmarks that need real meshes or hand files call [`shared_data_dir`] and skip,
//! with a printed reason, when it returns `None`. The files are never copied into the project.

use std::path::{Path, PathBuf};

/// The `shared/data` folder: `$GRASPDB_SHARED_DATA` if set, else `../shared/data` beside the
/// workspace root. `None` (and a line on stderr saying why) when it does not exist.
pub fn shared_data_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("GRASPDB_SHARED_DATA") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data"),
    };
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: shared test data not found at {} (set GRASPDB_SHARED_DATA)",
            dir.display()
        );
        None
    }
}

/// A file under `shared/data`, or `None` (with the reason printed) when it is absent.
pub fn shared_file(relative: &str) -> Option<PathBuf> {
    let path = shared_data_dir()?.join(relative);
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("skipped: {} not found", path.display());
        None
    }
}
