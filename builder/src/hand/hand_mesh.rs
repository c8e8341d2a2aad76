//! The closed hand mesh of one configuration (paper §III-A, Fig. 2 c–e).

use super::contact_zone::contact_centre;
use super::marching::{largest_component, marching_tetrahedra};
use super::signed_distance::{check_grid, signed_distance_grid_within, GridLayout};
use super::{HandError, HandKinematics};
use crate::budget::MemoryBudget;
use crate::mesh::SurfaceMesh;
use nalgebra::Vector3;

/// A hand mesh with its contact-zone centre.
#[derive(Debug, Clone, PartialEq)]
pub struct HandMesh {
    /// Welded, closed, 2-manifold, outward-oriented, in the hand root frame.
    pub mesh: SurfaceMesh,
    /// The contact-zone centre vertex (palmar, closest to the anchor).
    pub contact_vertex: u32,
    /// Outward unit normal at the contact vertex (NOT negated; matching negates it, §IV-B).
    pub contact_normal: Vector3<f64>,
    /// Number of smaller surface components that were dropped (0 for a connected hand).
    pub dropped_components: usize,
}

/// Builds the hand mesh for a joint vector (couplings and limits are enforced first) on a
/// grid of the given spacing ([`super::DEFAULT_SPACING`] = 2.2 mm in the paper).
///
/// Only the largest surface component is kept; a hand modelled with overlapping bodies has
/// exactly one, otherwise the number dropped is reported in `dropped_components` and logged.
/// Within the default [`MemoryBudget`].
pub fn hand_mesh(
    kin: &HandKinematics,
    joints: &[f64],
    spacing: f64,
) -> Result<HandMesh, HandError> {
    hand_mesh_within(kin, joints, spacing, &MemoryBudget::default())
}

/// Checks the hand mesh of `joints` at `spacing` against `budget` without making it (the
/// grid's size from the posed bodies' bounding boxes): how a hand is validated before a
/// build commits anything.
pub fn check_hand_mesh(
    kin: &HandKinematics,
    joints: &[f64],
    spacing: f64,
    budget: &MemoryBudget,
) -> Result<GridLayout, HandError> {
    check_joints(kin, joints)?;
    check_grid(&kin.bodies(joints), spacing, budget)
}

fn check_joints(kin: &HandKinematics, joints: &[f64]) -> Result<(), HandError> {
    if joints.len() != kin.joint_count() {
        return Err(HandError::JointCount {
            hand: kin.model().name.clone(),
            expected: kin.joint_count(),
            got: joints.len(),
        });
    }
    Ok(())
}

/// [`hand_mesh`] within `budget` (checked before the grid is allocated).
pub fn hand_mesh_within(
    kin: &HandKinematics,
    joints: &[f64],
    spacing: f64,
    budget: &MemoryBudget,
) -> Result<HandMesh, HandError> {
    check_joints(kin, joints)?;
    let bodies = kin.bodies(joints);
    let grid = signed_distance_grid_within(&bodies, spacing, budget)?;
    let (positions, triangles) = marching_tetrahedra(&grid);
    let (positions, triangles, dropped) = largest_component(&positions, &triangles);
    if triangles.is_empty() {
        return Err(HandError::EmptyMesh { spacing });
    }
    if dropped > 0 {
        tracing::warn!(
            hand = %kin.model().name,
            dropped,
            "hand mesh: dropped surface components not connected to the largest one"
        );
    }
    let mesh = SurfaceMesh::new(positions, triangles);
    let (contact_vertex, contact_normal) = contact_centre(kin, joints, &mesh)?;
    Ok(HandMesh {
        mesh,
        contact_vertex,
        contact_normal,
        dropped_components: dropped,
    })
}

/// True when every directed edge of the mesh appears exactly once and its reverse exactly
/// once: the mesh is closed, edge-manifold and consistently oriented.
pub fn is_closed(mesh: &SurfaceMesh) -> bool {
    let mut directed = std::collections::HashMap::with_capacity(mesh.triangles.len() * 3);
    for t in &mesh.triangles {
        for e in 0..3 {
            let key = (t[e], t[(e + 1) % 3]);
            if directed.insert(key, ()).is_some() {
                return false;
            }
        }
    }
    !mesh.triangles.is_empty()
        && directed
            .keys()
            .all(|&(a, b)| directed.contains_key(&(b, a)))
}
