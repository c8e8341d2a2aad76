//! Records the store keeps besides hands, descriptors, placements and grasps: object records,
//! stored meshes, hand patch records, per-unit build results and the build metadata.
//!
//! Every `input_hash` is a content hash of everything the record was computed from (file bytes,
//! scale, hand model, the parameters that feed it); the build skips a record whose hash matches.

use crate::descriptor::PatchDescriptor;
use crate::grasp::{Grasp, HandPlacement};
use crate::params::BuildParameters;
use crate::timings::StageTimings;
use serde::{Deserialize, Serialize};

/// One object of the store.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectRecord {
    /// The mesh file's stem (`mug_laas_move3d`), the object's name everywhere.
    pub name: String,
    /// The input file as given to the build.
    pub file: String,
    /// Content hash (FNV-1a 64) of the mesh file's bytes.
    pub mesh_hash: u64,
    /// Scale applied to the file's coordinates: object frame = file frame × `object_scale`.
    pub object_scale: f64,
    /// Coulomb friction μ used for this object's grasps (manifest, else the build parameter).
    pub friction: f64,
    /// Welded vertex and face counts after clean-up.
    pub vertex_count: u32,
    pub face_count: u32,
    /// Surface area (m²) and enclosed volume (m³) in the object frame.
    pub area: f64,
    pub volume: f64,
    /// The cleaned mesh is closed (no boundary edges).
    pub closed: bool,
    /// Number of patch descriptors stored (the sampled vertices that gave one).
    pub descriptors: u32,
    /// Warnings from mesh clean-up and descriptor computation.
    pub warnings: Vec<String>,
    /// Hash of (mesh bytes, scale, sampling and geodesic parameters): the descriptors' inputs.
    pub input_hash: u64,
    /// Seconds spent loading and describing this object when it was last built (`load`,
    /// `descriptors`; the other stages are per unit, in [`GraspSet::timings`]).
    pub timings: StageTimings,
}

/// A welded triangle mesh as stored, in the object frame, for export and rendering.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StoredMesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Area-weighted unit vertex normals, one per position.
    pub normals: Vec<[f64; 3]>,
}

/// The hand patch of one (hand, preshape): the hand mesh's contact-zone descriptor, with the
/// hand normals negated (paper §IV-B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandPatchRecord {
    pub hand: String,
    pub preshape: String,
    pub descriptor: PatchDescriptor,
    /// Vertex and face counts of the hand mesh it was computed on.
    pub mesh_vertices: u32,
    pub mesh_faces: u32,
    /// Hash of (hand model, preshape, hand-mesh and geodesic parameters).
    pub input_hash: u64,
}

/// What the build computed for one (object, hand, preshape): stored split into the placements
/// tree (`placements`) and the grasps tree (the rest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspSet {
    pub object: String,
    pub hand: String,
    pub preshape: String,
    /// Final grasps, in placement-rank order.
    pub grasps: Vec<Grasp>,
    /// Why there are no (stable) grasps, when that is the case ("hand cannot open wide enough").
    pub reasons: Vec<String>,
    /// Hash of (object input hash, hand patch input hash, friction, all parameters).
    pub input_hash: u64,
    /// Seconds spent matching and in the final configuration of this unit when it was last
    /// built, and its candidate count (`matching`, `final_configuration`, `candidates`).
    pub timings: StageTimings,
}

/// The ranked placements of one (object, hand, preshape), by dissimilarity (Ds, eq. 5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacementList {
    pub placements: Vec<HandPlacement>,
    /// Same as the matching [`GraspSet::input_hash`].
    pub input_hash: u64,
}

/// An input the build could not use, with the reason (it never stops a batch).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct FailedInput {
    pub file: String,
    pub reason: String,
}

/// Wall time spent in one stage of the build, summed over the work items of that stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTiming {
    /// `load`, `descriptors`, `hand_patches`, `plan`, `write`, ...
    pub stage: String,
    /// Seconds of CPU-thread time (summed over parallel tasks).
    pub seconds: f64,
    /// Work items done in this stage (skipped ones not counted).
    pub items: u64,
}

/// What a build recorded about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildMetadata {
    pub schema_version: u32,
    /// Version of the graspdb binary that built it.
    pub builder_version: String,
    pub parameters: BuildParameters,
    /// Hands and preshapes built, as `(hand, [preshape])`.
    pub hands: Vec<(String, Vec<String>)>,
    /// `Some((i, n))` for a shard build (`--shard i/n`), `None` for a whole or merged store.
    pub shard: Option<(u32, u32)>,
    /// Seconds since the Unix epoch when the build started and finished.
    pub started_unix: u64,
    pub finished_unix: u64,
    /// Wall-clock seconds of the whole build.
    pub wall_seconds: f64,
    pub stages: Vec<StageTiming>,
    /// Units (object × hand × preshape) computed and skipped as unchanged.
    pub units_built: u64,
    pub units_skipped: u64,
    /// Inputs that failed, sorted by file.
    pub failed: Vec<FailedInput>,
}
