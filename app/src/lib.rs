//! What the `graspdb` commands do, without flags and without printing.
//!
//! The CLI (`src/cmd`) parses flags, calls this crate and prints what it returns; the geometry
//! lives in `graspdb-builder` (which does no store I/O and prints nothing), the store in
//! `graspdb-store`. This crate holds what joins them:
//! * [`build`]: the batch build driver over objects × hands × preshapes into a new store
//!   generation (incremental, sharded, checkpointed), with progress reported through the
//!   [`build::progress::Progress`] trait that the CLI implements.

pub mod build;
