//! [`GeometryStages`]: the real pipeline (`graspdb-builder`) behind the build driver.
//!
//! Mesh input goes through `mesh::io` (every format, clean-up) and `mesh::scale`; object
//! descriptors through `pipeline::describe_object`; the hand patch through
//! `pipeline::describe_hand_patch`; matching, the final configuration and stability through
//! `pipeline::plan_with_descriptors`, so that stored descriptors and hand patches are reused.

use super::stages::{PlanOutput, PreparedObject, ScaleSpec, Stages};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::io::{load_mesh_bytes, MeshFormat};
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_builder::pipeline;
use graspdb_schema::store_records::HandPatchRecord;
use graspdb_schema::{BuildParameters, HandModel, PatchDescriptor};
use std::path::Path;

/// The production stages.
#[derive(Debug, Default, Clone, Copy)]
pub struct GeometryStages;

impl Stages for GeometryStages {
    fn load_hand(&self, path: &Path, text: &str) -> Result<HandModel, String> {
        let origin = path.display().to_string();
        HandModel::from_toml_str(text, &origin).map_err(|e| e.to_string())
    }

    fn load_object(
        &self,
        path: &Path,
        bytes: &[u8],
        scale: ScaleSpec,
    ) -> Result<PreparedObject, String> {
        let origin = path.display().to_string();
        let format = MeshFormat::from_path(path).ok_or_else(|| {
            format!("{origin}: unknown mesh extension (expected obj, off, ply or stl)")
        })?;
        let loaded = load_mesh_bytes(bytes, format, &origin).map_err(|e| e.to_string())?;
        let mut mesh = loaded.mesh;
        let object_scale = match scale {
            ScaleSpec::Factor(f) => {
                if f != 1.0 {
                    mesh.map_positions(|p| p * f);
                }
                f
            }
            ScaleSpec::LongestSide(l) => scale_to_longest_side(&mut mesh, l),
        };
        if !(object_scale.is_finite() && object_scale > 0.0) {
            return Err(format!("{origin}: cannot scale (factor {object_scale})"));
        }
        Ok(PreparedObject {
            mesh,
            object_scale,
            closed: loaded.report.closed,
            warnings: loaded.report.warnings,
        })
    }

    fn describe_object(
        &self,
        object: &PreparedObject,
        params: &BuildParameters,
    ) -> Result<Vec<PatchDescriptor>, String> {
        let descriptors = pipeline::describe_object(&object.mesh, params);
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
            pipeline::describe_hand_patch(&kin, preshape, params).map_err(|e| e.to_string())?;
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

    fn plan(
        &self,
        object: &PreparedObject,
        descriptors: &[PatchDescriptor],
        hand: &HandModel,
        hand_patch: &HandPatchRecord,
        params: &BuildParameters,
    ) -> Result<PlanOutput, String> {
        let kin = HandKinematics::new(hand).map_err(|e| e.to_string())?;
        let planned = pipeline::plan_with_descriptors(
            &object.mesh,
            descriptors,
            &hand_patch.descriptor,
            &kin,
            &hand_patch.preshape,
            params,
        )
        .map_err(|e| e.to_string())?;
        Ok(PlanOutput {
            placements: planned.placements,
            grasps: planned.grasps,
            reasons: planned.reasons,
        })
    }
}
