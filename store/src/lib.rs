//! The graspdb store: typed sled trees of checksummed bincode records, organised in
//! generations that are published atomically.
//!
//! * [`Store`] — read-only snapshot of the current generation (what `query`, `list`, `serve`
//!   and `export` use).
//! * [`StoreWriter`] — builds the next generation from the current one and publishes it.
//! * [`merge()`] — combines shard stores.
//!
//! Layout on disk: `DIR/CURRENT` (the pointer, see [`generation`]), `DIR/gen-<N>/` (one sled
//! database per generation, trees in [`trees`]), `DIR/WRITER.lock`. Record format: [`record`].
//! Keys: `graspdb_schema::keys`.

pub(crate) mod db;
pub mod error;
pub mod generation;
pub mod hash;
pub mod merge;
pub mod reader;
pub mod record;
pub mod trees;
pub mod writer;

pub use error::StoreError;
pub use merge::{merge, MergeReport};
pub use reader::Store;
pub use writer::{StoreWriter, DEFAULT_KEEP};
