//! The store's errors. Every variant names the path, tree or key at fault.

use std::path::PathBuf;

/// Anything that can go wrong opening, reading or writing a store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The store directory does not exist.
    #[error("no grasp store at {path}: the directory does not exist (run `graspdb build --store {path}` first)")]
    NotFound { path: PathBuf },
    /// The directory exists but no generation was ever completed in it.
    #[error("{path} holds no complete store generation (no CURRENT pointer): no build has finished there")]
    NoGeneration { path: PathBuf },
    /// The CURRENT pointer file cannot be parsed or names a missing generation.
    #[error("bad store pointer {path}: {reason}")]
    BadPointer { path: PathBuf, reason: String },
    /// The store was written by another schema version of graspdb.
    #[error("{path} was written with store schema version {found}, this graspdb reads version {expected}: rebuild the store with this version (graspdb build --store into a new directory)")]
    SchemaVersion {
        path: PathBuf,
        found: u32,
        expected: u32,
    },
    /// The generation named by CURRENT lacks its completion marker.
    #[error("store generation {path} is incomplete (no completion marker)")]
    Incomplete { path: PathBuf },
    /// A record failed its checksum or does not decode: it is reported, never served.
    #[error("corrupt record in tree `{tree}` at key {key}: {reason}")]
    Corrupt {
        tree: String,
        key: String,
        reason: String,
    },
    /// A value could not be encoded.
    #[error("cannot encode record for tree `{tree}` at key {key}: {reason}")]
    Encode {
        tree: String,
        key: String,
        reason: String,
    },
    /// An error from sled on the generation at `path`.
    #[error("sled error on {path}: {source}")]
    Sled {
        path: PathBuf,
        #[source]
        source: sled::Error,
    },
    /// A file-system error on `path`.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Another writer holds the store's writer lock.
    #[error("another build is writing to {path} (lock file {lock} is held)")]
    Busy { path: PathBuf, lock: PathBuf },
    /// Shard stores that cannot be merged.
    #[error("cannot merge {path}: {reason}")]
    Merge { path: PathBuf, reason: String },
}

impl StoreError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> StoreError {
        StoreError::Io {
            path: path.into(),
            source,
        }
    }
    pub(crate) fn sled(path: impl Into<PathBuf>, source: sled::Error) -> StoreError {
        StoreError::Sled {
            path: path.into(),
            source,
        }
    }
}
