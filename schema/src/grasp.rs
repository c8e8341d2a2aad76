//! Hand placements (paper §IV-D) and final grasps (paper §V).

use crate::pose::Pose;
use serde::{Deserialize, Serialize};

/// One candidate hand pose from surface matching, before the final configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandPlacement {
    /// Index of the object sample (into the object's descriptor list).
    pub sample: u32,
    /// Object ← hand root.
    pub pose: Pose,
    /// Ds, eq. 5.
    pub dissimilarity: f64,
    /// Si of the object patch.
    pub shape_index: f64,
    /// Sd of the object patch.
    pub symmetry_distance: f64,
}

/// A contact between hand and object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Point on the object surface, object frame.
    pub point: [f64; 3],
    /// Object's outward normal at the point.
    pub normal: [f64; 3],
    /// Index of the hand link (into `HandModel::links`).
    pub link: u16,
}

/// A final, checked grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Preshape it started from.
    pub preshape: String,
    /// Rank of the placement it came from (0-based, by Ds).
    pub placement_rank: u32,
    /// Object sample the placement was matched at.
    pub sample: u32,
    /// Object ← hand root, after the palm adjustment.
    pub pose: Pose,
    /// Joint values in `HandModel::joints` order (rad for revolute joints, m for prismatic
    /// ones), couplings applied.
    pub joints: Vec<f64>,
    /// Ds of the placement (eq. 5).
    pub dissimilarity: f64,
    /// Ferrari–Canny ε (L1, the hull of the union of primitive wrenches).
    pub epsilon: f64,
    /// ε > 0.
    pub stable: bool,
    /// Contacts, clustered per link, object frame.
    pub contacts: Vec<Contact>,
    /// Every superellipsoid of the hand at this grasp, posed in the object frame, so the grasp
    /// can be checked without the hand's kinematics.
    #[serde(default)]
    pub bodies: Vec<BodyPose>,
}

/// One hand superellipsoid posed in the object frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyPose {
    /// Index of the hand link (into `HandModel::links`).
    pub link: u16,
    /// Object ← body.
    pub pose: Pose,
    /// a1, a2, a3 (m).
    pub semi_axes: [f64; 3],
    /// ε1, ε2.
    pub exponents: [f64; 2],
}

/// The one grasp ranking of graspdb: "rank" in `query`, `plan`, `export`, `render` and the
/// query index means this order. Stable grasps first, then ε descending, then Ds (eq. 5)
/// ascending. Equal keys keep their stored order (sort stably).
pub fn quality_order(a: (bool, f64, f64), b: (bool, f64, f64)) -> std::cmp::Ordering {
    b.0.cmp(&a.0)
        .then(b.1.total_cmp(&a.1))
        .then(a.2.total_cmp(&b.2))
}

impl Grasp {
    /// `(stable, ε, Ds)`, the key of [`quality_order`].
    pub fn quality_key(&self) -> (bool, f64, f64) {
        (self.stable, self.epsilon, self.dissimilarity)
    }
}

/// Sorts grasps into rank order ([`quality_order`]), stably.
pub fn rank_grasps(grasps: &mut [Grasp]) {
    grasps.sort_by(|a, b| quality_order(a.quality_key(), b.quality_key()));
}
