//! The graspdb store: typed sled trees of checksummed bincode records, organised in
//! generations that are published atomically.
//!
//! * [`Store`] — read-only snapshot of the current generation (what `query`, `list`, `serve`
//!   and `export` use).
//! * [`StoreWriter`] — builds the next generation from the current one and publishes it.
//! * [`merge()`] — combines shard stores.
//!
//! Layout on disk: `DIR/CURRENT` (the pointer, see [`generation`]),
//! `DIR/generations/gen-<N>.gdb` (one immutable, checksummed file per published generation,
//! see [`gen_file`]; trees in [`trees`]), `DIR/work/` (the builder's sled database of the
//! generation being built, only while a build runs), `DIR/WRITER.lock`. Record format:
//! [`record`]. Keys: [`keys`]. What a new generation starts from: [`seed`].
//! Checking a whole store: [`verify`].

pub(crate) mod db;
pub mod error;
pub mod gen_file;
pub mod generation;
pub mod hash;
pub mod identity;
pub mod keys;
pub mod merge;
pub mod reader;
pub mod record;
pub mod seed;
pub mod trees;
pub mod verify;
pub mod writer;

pub use error::StoreError;
pub use identity::StoreId;
pub use merge::{merge, merge_with, MergeOptions, MergeReport};
pub use reader::Store;
pub use writer::{StoreWriter, DEFAULT_KEEP};
