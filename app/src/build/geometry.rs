//! [`GeometryStages`]: the real pipeline (`graspdb-builder`) behind the build driver.
//!
//! Mesh and hand input go through [`crate::input`] (the one loader every command uses); object
//! descriptors through `pipeline::describe_object`; the hand patch through
//! `pipeline::describe_hand_patch`; matching, the final configuration and stability through
//! `pipeline::plan_with_descriptors`, so that stored descriptors and hand patches are reused.

use super::stages::{ObjectFile, PlanOutput, PlanUnit, PreparedObject, Stages};
use crate::input;
use graspdb_builder::budget::MemoryBudget;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::pipeline;
use graspdb_schema::store_records::HandPatchRecord;
use graspdb_schema::{BuildParameters, HandModel, PatchDescriptor};
use std::path::Path;

/// Longest side (m) of an object the build accepts (the loader's, [`input::MAX_OBJECT_SIDE`]);
/// larger ones are refused with a hint at `--unit` or `--longest-side` before any allocation
/// that grows with size.
pub const MAX_OBJECT_SIDE: f64 = input::MAX_OBJECT_SIDE;

/// The production stages, every input-driven allocation of an object (or a hand preshape)
/// within `budget`.
#[derive(Debug, Default, Clone, Copy)]
pub struct GeometryStages {
    pub budget: MemoryBudget,
}

impl Stages for GeometryStages {
    fn load_hand(&self, path: &Path, text: &str) -> Result<HandModel, String> {
        input::parse_hand(text, &path.display().to_string()).map_err(|e| e.to_string())
    }

    fn check_hand(
        &self,
        hand: &HandModel,
        preshape: &str,
        params: &BuildParameters,
    ) -> Result<(), String> {
        let kin = HandKinematics::new(hand).map_err(|e| e.to_string())?;
        let joints = kin.preshape(preshape).map_err(|e| e.to_string())?;
        match graspdb_builder::hand::check_hand_mesh(
            &kin,
            &joints,
            params.hand_mesh.grid_spacing,
            &self.budget,
        ) {
            Err(e @ graspdb_builder::hand::HandError::Budget(_)) => Err(e.to_string()),
            // Other faults (no bodies, ...) are the hand patch stage's to report, as before.
            _ => Ok(()),
        }
    }

    fn load_object(&self, file: &ObjectFile<'_>) -> Result<PreparedObject, String> {
        // The loader refuses an object over MAX_OBJECT_SIDE before any size-driven
        // allocation (surface points, descriptors), naming it and suggesting --unit.
        let opts = input::LoadOptions::from(file.scale).with_budget(self.budget);
        input::load_object_bytes(file.path, file.bytes, &opts).map_err(|e| e.to_string())
    }

    fn describe_object(
        &self,
        object: &PreparedObject,
        params: &BuildParameters,
    ) -> Result<Vec<PatchDescriptor>, String> {
        let descriptors = pipeline::describe_object(&object.mesh, params, &self.budget)
            .map_err(|e| e.to_string())?;
        if descriptors.is_empty() {
            return Err(
                "no surface patch could be described (mesh too small or degenerate)".into(),
            );
        }
        Ok(descriptors)
    }

    fn hand_patch(
        &self,
        hand: &HandModel,
        preshape: &str,
        params: &BuildParameters,
    ) -> Result<HandPatchRecord, String> {
        let kin = HandKinematics::new(hand).map_err(|e| e.to_string())?;
        let (descriptor, hmesh) =
            pipeline::describe_hand_patch(&kin, preshape, params, &self.budget)
                .map_err(|e| e.to_string())?;
        Ok(HandPatchRecord {
            hand: hand.name.clone(),
            preshape: preshape.to_string(),
            descriptor,
            mesh_vertices: u32::try_from(hmesh.mesh.positions.len()).unwrap_or(u32::MAX),
            mesh_faces: u32::try_from(hmesh.mesh.triangles.len()).unwrap_or(u32::MAX),
            // The driver fills in the hash of its inputs.
            input_hash: 0,
        })
    }

    fn plan(&self, unit: &PlanUnit<'_>) -> Result<PlanOutput, String> {
        let kin = HandKinematics::new(unit.hand).map_err(|e| e.to_string())?;
        let input = pipeline::Described {
            mesh: &unit.object.mesh,
            descriptors: unit.descriptors,
            hand_patch: &unit.hand_patch.descriptor,
            kin: &kin,
            preshape: &unit.hand_patch.preshape,
        };
        let planned = pipeline::plan_with_descriptors(&input, unit.params, &self.budget)
            .map_err(|e| e.to_string())?;
        Ok(PlanOutput {
            placements: planned.placements,
            grasps: planned.grasps,
            reasons: planned.reasons,
            timings: planned.timings,
        })
    }
}
