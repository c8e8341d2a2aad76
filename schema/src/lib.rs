//! Types every graspdb crate shares.
//!
//! This crate does no I/O and has no heavy dependencies: it holds the hand model and its
//! validation, patch descriptors, placements and grasps, build parameters, store keys and the
//! shared-memory request/reply types. Geometry here is plain `f64` arrays; [`Pose`] holds the
//! one conversion to and from `nalgebra` (with the one quaternion tolerance).

pub mod descriptor;
pub mod grasp;
pub mod hand;
pub mod ipc;
pub mod params;
pub mod pose;
pub mod store_records;
pub mod timings;
pub mod toml_error;

pub use descriptor::PatchDescriptor;
pub use grasp::{BodyPose, Contact, Grasp, HandPlacement};
pub use hand::{HandModel, HandModelError, JointType};
pub use params::BuildParameters;
pub use pose::Pose;
pub use store_records::{BuildMetadata, FailedInput, ObjectRecord, StoredMesh};
pub use timings::StageTimings;

/// Version of every persisted and shared type in this crate. Bump it when a stored record or a
/// shared-memory message changes shape; the store refuses to open a different version.
pub const SCHEMA_VERSION: u32 = 3;
