//! The hand patch descriptor of one preshape (paper §III-A and §IV-B).
//!
//! The hand mesh of the preshape is built from the superellipsoid model, and the patch is
//! described at the contact-zone centre (the palmar vertex nearest the anchor on the middle
//! finger's middle phalanx) with every normal negated, using the same M, K and R as the objects,
//! so that hand and object descriptors compare directly. The descriptor is in the hand-root
//! frame, which makes [`super::placement::place_hand`] yield object ← hand-root poses.

use crate::descriptor::patch::{describe_patch, DescriptorError, DescriptorParams};
use crate::geodesic::fast_marching::FastMarching;
use crate::geodesic::topology::MeshTopology;
use crate::hand::hand_mesh::{hand_mesh_within, HandMesh};
use crate::hand::kinematics::HandKinematics;
use crate::hand::HandError;
use graspdb_schema::params::{GeodesicParams, HandMeshParams};
use graspdb_schema::PatchDescriptor;

/// Errors computing a hand patch; each names the hand and preshape.
#[derive(Debug, thiserror::Error)]
pub enum HandPatchError {
    #[error("hand {hand:?}, preshape {preshape:?}: {source}")]
    Hand {
        hand: String,
        preshape: String,
        #[source]
        source: HandError,
    },
    #[error("hand {hand:?}, preshape {preshape:?}: contact-zone patch: {source}")]
    Descriptor {
        hand: String,
        preshape: String,
        #[source]
        source: DescriptorError,
    },
}

/// One preshape's hand patch: the descriptor (negated normals, hand-root frame), the joint
/// values it was computed at, and the hand mesh it was computed on.
#[derive(Debug, Clone)]
pub struct HandPatch {
    pub preshape: String,
    /// Full joint vector, couplings applied (`HandModel::joints` order).
    pub joints: Vec<f64>,
    pub descriptor: PatchDescriptor,
    pub mesh: HandMesh,
}

/// Descriptor parameters from the build's geodesic parameters (the objects use the same).
pub fn descriptor_params(geodesic: &GeodesicParams) -> DescriptorParams {
    DescriptorParams::from(geodesic)
}

/// Describes the patch at the contact vertex of an already built hand mesh, normals negated.
pub fn describe_hand_patch(
    hand: &HandMesh,
    geodesic: &GeodesicParams,
) -> Result<PatchDescriptor, DescriptorError> {
    let topo = MeshTopology::new(&hand.mesh);
    let mut fm = FastMarching::new(hand.mesh.vertex_count());
    let described = describe_patch(
        &hand.mesh,
        &topo,
        &mut fm,
        hand.contact_vertex,
        &descriptor_params(geodesic),
        true,
    )?;
    Ok(described.descriptor)
}

/// Builds the hand mesh of `preshape` and describes its contact-zone patch, within the
/// default memory budget.
pub fn hand_patch(
    kin: &HandKinematics,
    preshape: &str,
    mesh_params: &HandMeshParams,
    geodesic: &GeodesicParams,
) -> Result<HandPatch, HandPatchError> {
    hand_patch_within(
        kin,
        preshape,
        mesh_params,
        geodesic,
        &crate::budget::MemoryBudget::default(),
    )
}

/// [`hand_patch`] within `budget`: the hand mesh (grid, mesh and the patch's topology) is
/// checked before its grid is allocated.
pub fn hand_patch_within(
    kin: &HandKinematics,
    preshape: &str,
    mesh_params: &HandMeshParams,
    geodesic: &GeodesicParams,
    budget: &crate::budget::MemoryBudget,
) -> Result<HandPatch, HandPatchError> {
    let hand = kin.model().name.clone();
    let wrap = |source| HandPatchError::Hand {
        hand: hand.clone(),
        preshape: preshape.to_string(),
        source,
    };
    let joints = kin.preshape(preshape).map_err(wrap)?;
    let mesh = hand_mesh_within(kin, &joints, mesh_params.grid_spacing, budget).map_err(wrap)?;
    let descriptor =
        describe_hand_patch(&mesh, geodesic).map_err(|source| HandPatchError::Descriptor {
            hand: hand.clone(),
            preshape: preshape.to_string(),
            source,
        })?;
    Ok(HandPatch {
        preshape: preshape.to_string(),
        joints,
        descriptor,
        mesh,
    })
}
