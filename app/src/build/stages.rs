//! The seam between the batch driver and the geometry: the [`Stages`] trait.
//!
//! The driver (incremental bookkeeping, sharding, parallelism, progress, failure records,
//! store writes) is independent of how each stage is computed. The CLI plugs in the real
//! pipeline (mesh I/O, descriptors, matching, adjustment, stability); tests of the driver's own
//! logic plug in small deterministic stages. Every method returns a plain `String` reason on
//! failure: the driver records it against the input file and carries on.

use graspdb_schema::store_records::HandPatchRecord;
use graspdb_schema::{BuildParameters, Grasp, HandModel, HandPlacement, PatchDescriptor};
use std::path::Path;

pub use crate::input::{PreparedObject, ScaleSpec};

/// What planning one (object, hand, preshape) gave.
#[derive(Debug, Clone, Default)]
pub struct PlanOutput {
    /// Ranked placements (by Ds, eq. 5).
    pub placements: Vec<HandPlacement>,
    /// Final grasps of the top candidates.
    pub grasps: Vec<Grasp>,
    /// Why no (stable) grasp exists, when none does.
    pub reasons: Vec<String>,
    /// Matching and final-configuration seconds of this unit, and its candidates.
    pub timings: graspdb_schema::StageTimings,
}

/// An object input file as the driver read (and hashed) it, and how to scale it.
#[derive(Debug, Clone, Copy)]
pub struct ObjectFile<'a> {
    /// For messages and the format (by extension).
    pub path: &'a Path,
    pub bytes: &'a [u8],
    pub scale: ScaleSpec,
}

/// What planning one (object, hand, preshape) unit takes; the preshape is the hand patch's.
#[derive(Debug, Clone, Copy)]
pub struct PlanUnit<'a> {
    pub object: &'a PreparedObject,
    /// The object's patch descriptors (stored or just computed).
    pub descriptors: &'a [PatchDescriptor],
    pub hand: &'a HandModel,
    pub hand_patch: &'a HandPatchRecord,
    /// `stability.friction` is already the object's friction.
    pub params: &'a BuildParameters,
}

/// The per-object and per-hand computations the driver schedules.
pub trait Stages: Sync {
    /// Reads and validates a hand file; an error names `path` (it is printed as it is).
    fn load_hand(&self, path: &Path, text: &str) -> Result<HandModel, String>;

    /// Checks, before anything is computed or committed, that the hand can be meshed in
    /// `preshape` within the stages' memory budget (the grid from the posed bodies' bounding
    /// boxes, nothing allocated). A hand that fails fails the build. The default accepts.
    fn check_hand(
        &self,
        _hand: &HandModel,
        _preshape: &str,
        _params: &BuildParameters,
    ) -> Result<(), String> {
        Ok(())
    }

    /// Parses, cleans and scales a mesh file whose bytes the driver has already read.
    fn load_object(&self, file: &ObjectFile<'_>) -> Result<PreparedObject, String>;

    /// Patch descriptors of the object's sampled vertices (paper §IV-A to §IV-C).
    fn describe_object(
        &self,
        object: &PreparedObject,
        params: &BuildParameters,
    ) -> Result<Vec<PatchDescriptor>, String>;

    /// The hand patch of one preshape: hand mesh, contact-zone descriptor with negated normals.
    /// The driver fills in `input_hash`.
    fn hand_patch(
        &self,
        hand: &HandModel,
        preshape: &str,
        params: &BuildParameters,
    ) -> Result<HandPatchRecord, String>;

    /// Matching, final configuration and stability for one (object, hand, preshape) unit.
    fn plan(&self, unit: &PlanUnit<'_>) -> Result<PlanOutput, String>;
}
