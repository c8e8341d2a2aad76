//! What the `graspdb` commands do, without flags and without printing.
//!
//! The CLI (`src/cmd`) parses flags, calls this crate and prints what it returns; the geometry
//! lives in `graspdb-builder` (which does no store I/O and prints nothing), the store in
//! `graspdb-store`. This crate holds what joins them:
//! * [`bench`]: `bench query`, iceoryx2 in each wait mode beside the Unix-socket baseline;
//! * [`build`]: the batch build driver over objects × hands × preshapes into a new store
//!   generation (incremental, sharded, checkpointed), with progress reported through the
//!   [`build::progress::Progress`] trait that the CLI implements;
//! * [`input`]: the one loader of object meshes and hands (`--hand` specs, the built-in SAH);
//! * [`lookup`]: store lookups of one object (default hand, damaged records, close names) and
//!   the one ranking (the query index's order);
//! * [`plan`]: one object without a store (`plan`, `match`), returning report structs;
//! * [`service`]: `query --via-service` without the transport (request, reply join);
//! * [`show`]: what `export` and `render` draw (store object or mesh, grasps or placements).

pub mod bench;
pub mod build;
pub mod input;
pub mod json;
pub mod lookup;
pub mod moveit;
pub mod plan;
pub mod service;
pub mod show;
