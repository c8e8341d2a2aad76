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
    /// Ds, eq. 5; for a parallel jaw's antipodal placements (`graspdb_builder::matching::
    /// antipodal`), the pair's antipodal angle in radians, which ranks them alike.
    pub dissimilarity: f64,
    /// Si of the object patch.
    pub shape_index: f64,
    /// Sd of the object patch.
    pub symmetry_distance: f64,
}

/// A contact between hand and object. `L` is how the touching link is named: its index (into
/// `HandModel::links`) as stored, or its name in the CLI's grasp JSON (`graspdb_app::json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact<L = u16> {
    /// Point on the object surface, object frame.
    pub point: [f64; 3],
    /// Object's outward normal at the point.
    pub normal: [f64; 3],
    /// The touching hand link.
    pub link: L,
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
    /// Ds of the placement (eq. 5), or its antipodal angle for a parallel jaw ([`HandPlacement`]).
    pub dissimilarity: f64,
    /// Ferrari–Canny ε (L1, the hull of the union of primitive wrenches).
    pub epsilon: f64,
    /// ε > [`EPSILON_FLOOR`] ([`is_stable`]), set by the pipeline. Readers rank and filter by
    /// [`Grasp::is_stable`], which also checks ε, so a record written when "stable" meant
    /// ε > 0 is not taken for stable.
    pub stable: bool,
    /// Contacts, clustered per link, object frame.
    pub contacts: Vec<Contact>,
    /// Every superellipsoid of the hand at this grasp, posed in the object frame, so the grasp
    /// can be checked without the hand's kinematics.
    #[serde(default)]
    pub bodies: Vec<BodyPose>,
}

/// One hand superellipsoid posed in the object frame. `L` names its link as in [`Contact`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyPose<L = u16> {
    /// The hand link.
    pub link: L,
    /// Object ← body.
    pub pose: Pose,
    /// a1, a2, a3 (m).
    pub semi_axes: [f64; 3],
    /// ε1, ε2.
    pub exponents: [f64; 2],
}

/// ε at or below which a grasp is not stable (normalised wrench units): a floor that Qhull's
/// joggled round-off cannot cross, derived in `graspdb_builder::stability::stable`
/// (docs/design/stability.md, "The ε floor"). ε = 1e-4 is not force closure.
pub const EPSILON_FLOOR: f64 = 1e-3;

/// A grasp is stable (force closure with margin) iff its Ferrari–Canny ε is above
/// [`EPSILON_FLOOR`]. The one definition: the pipeline, the rank order and the query filters
/// all use it.
pub fn is_stable(epsilon: f64) -> bool {
    epsilon > EPSILON_FLOOR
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
    /// Stable as every reader means it: flagged stable by the pipeline and ε above
    /// [`EPSILON_FLOOR`] (a record from a build whose rule was ε > 0 may carry the flag with
    /// an ε under the floor).
    pub fn is_stable(&self) -> bool {
        self.stable && is_stable(self.epsilon)
    }

    /// `(stable, ε, Ds)`, the key of [`quality_order`].
    pub fn quality_key(&self) -> (bool, f64, f64) {
        (self.is_stable(), self.epsilon, self.dissimilarity)
    }
}

/// Sorts grasps into rank order ([`quality_order`]), stably.
pub fn rank_grasps(grasps: &mut [Grasp]) {
    grasps.sort_by(|a, b| quality_order(a.quality_key(), b.quality_key()));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grasp(epsilon: f64, stable: bool, ds: f64) -> Grasp {
        Grasp {
            preshape: "p".into(),
            placement_rank: 0,
            sample: 0,
            pose: Pose::IDENTITY,
            joints: vec![],
            dissimilarity: ds,
            epsilon,
            stable,
            contacts: vec![],
            bodies: vec![],
        }
    }

    #[test]
    fn stable_means_epsilon_above_the_floor() {
        assert!(!is_stable(0.0));
        assert!(!is_stable(1.3e-4));
        assert!(!is_stable(EPSILON_FLOOR));
        assert!(is_stable(1.0001e-3));
        assert!(!is_stable(f64::NAN));
    }

    /// What broke: ε = 1.3e-4 was "stable" (ε > 0) and ranked above grasps that are not.
    #[test]
    fn an_old_stable_flag_under_the_floor_ranks_as_unstable() {
        let mut gs = vec![
            grasp(1.3e-4, true, 0.0),
            grasp(0.0, false, 0.5),
            grasp(5e-3, true, 0.9),
        ];
        assert!(!gs[0].is_stable() && gs[2].is_stable());
        rank_grasps(&mut gs);
        let eps: Vec<f64> = gs.iter().map(|g| g.epsilon).collect();
        assert_eq!(eps, vec![5e-3, 1.3e-4, 0.0]);
    }
}
