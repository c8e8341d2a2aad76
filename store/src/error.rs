//! The store's errors. Every variant names the path, tree or key at fault.

use std::path::PathBuf;

/// Anything that can go wrong opening, reading or writing a store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The store directory does not exist.
    #[error("no grasp store at {path}: the directory does not exist (run `graspdb build --store {path}` first)")]
    NotFound { path: PathBuf },
    /// The store path is a file (or anything else that is not a directory).
    #[error("{path} is not a directory, and a grasp store is one")]
    NotADirectory { path: PathBuf },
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
    /// A generation file whose structure is damaged (both header or both index copies) or
    /// that is truncated: none of its records can be located.
    #[error("generation file {path} is damaged: {reason}")]
    Unreadable { path: PathBuf, reason: String },
    /// No generation of the store can be read at all.
    #[error("{path} holds no readable generation: {reason} (run `graspdb verify --store {path}` for details; `graspdb build` with every input rebuilds it)")]
    NoReadableGeneration { path: PathBuf, reason: String },
    /// Damaged records that no intact generation holds and this build did not rebuild.
    #[error("{path}: damaged records that no intact generation holds and this build did not rebuild: {what}; add those inputs to the build so they are rebuilt (`graspdb verify --store {path}` lists the damage); nothing was published")]
    Unrecovered { path: PathBuf, what: String },
    /// A store of the earlier layout (one sled folder per generation).
    #[error("{path} is a store of an earlier graspdb layout (sled folders gen-<N>/): build it again into a new directory")]
    OldLayout { path: PathBuf },
    /// The device holding the store is full.
    #[error("no space left on the device holding {path}: this build published nothing and readers still see the previous generation; free some space and build again")]
    NoSpace { path: PathBuf },
    /// A record failed its checksum or does not decode: it is reported, never served.
    /// `path` is the file holding it (a generation file, or the work database of a build).
    #[error("corrupt record in tree `{tree}` at key {key} of {path}: {reason}")]
    Corrupt {
        path: PathBuf,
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

fn is_enospc(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::StorageFull || e.raw_os_error() == Some(28)
}

impl StoreError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> StoreError {
        let path = path.into();
        if is_enospc(&source) {
            return StoreError::NoSpace { path };
        }
        StoreError::Io { path, source }
    }
    pub(crate) fn sled(path: impl Into<PathBuf>, source: sled::Error) -> StoreError {
        let path = path.into();
        match &source {
            sled::Error::Io(io) if is_enospc(io) => StoreError::NoSpace { path },
            _ => StoreError::Sled { path, source },
        }
    }
}
