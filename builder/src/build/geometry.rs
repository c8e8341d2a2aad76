//! [`GeometryStages`]: the real pipeline behind the build driver.
//!
//! Mesh input is wired to `mesh::io` (every format, clean-up) and `mesh::scale`.
//!
//! **Unfinished:** the descriptor, hand-patch and planning stages (`geodesic`/`descriptor`,
//! `hand::hand_mesh`, `pipeline::plan_object`) were not on `main` when this was written, so
//! those three methods return an error naming the missing stage and every object is reported
//! as failed with that reason. Wiring them is three calls: `descriptor::describe_samples` on
//! `mesh::sampling::sample_vertices`, `hand::hand_mesh` + `describe_patch` at the contact
//! vertex with negated normals, and `pipeline::plan_object`.

use super::stages::{PlanOutput, PreparedObject, ScaleSpec, Stages};
use crate::mesh::io::{load_mesh_bytes, MeshFormat};
use crate::mesh::scale::scale_to_longest_side;
use graspdb_schema::store_records::HandPatchRecord;
use graspdb_schema::{BuildParameters, HandModel, PatchDescriptor};
use std::path::Path;

/// The production stages.
#[derive(Debug, Default, Clone, Copy)]
pub struct GeometryStages;

fn not_merged(stage: &str) -> String {
    format!("the {stage} stage is not available in this build of graspdb (not merged yet)")
}

impl Stages for GeometryStages {
    fn load_hand(&self, path: &Path, text: &str) -> Result<HandModel, String> {
        let model: HandModel = toml::from_str(text)
            .map_err(|e| format!("{}: not a hand model: {e}", path.display()))?;
        if model.name.is_empty() {
            return Err(format!("{}: name: must not be empty", path.display()));
        }
        Ok(model)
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
        _object: &PreparedObject,
        _params: &BuildParameters,
    ) -> Result<Vec<PatchDescriptor>, String> {
        Err(not_merged("patch descriptor (geodesic circles, QSD)"))
    }

    fn hand_patch(
        &self,
        _hand: &HandModel,
        _preshape: &str,
        _params: &BuildParameters,
    ) -> Result<HandPatchRecord, String> {
        Err(not_merged("hand mesh"))
    }

    fn plan(
        &self,
        _object: &PreparedObject,
        _descriptors: &[PatchDescriptor],
        _hand: &HandModel,
        _hand_patch: &HandPatchRecord,
        _params: &BuildParameters,
    ) -> Result<PlanOutput, String> {
        Err(not_merged("final configuration and stability"))
    }
}
