//! The machine-readable grasp JSON shared by `graspdb plan --json` and `graspdb query --json`
//! (design.md): plain serde structs built from schema types only, so `query` need not link the
//! builder.
//!
//! `{"object", "object_scale", "hand", "generation", "store_id", "frame_id", "hand_base_link",
//! "grasps": [{"rank", "grasp_id", "preshape", "pose": {"translation", "rotation"}, "joints":
//! {NAME: rad, or m for a prismatic joint}, "dissimilarity", "epsilon", "stable", "approach", "contacts": [{"point",
//! "normal", "link"}], "bodies": [{"link", "pose", "semi_axes", "exponents"}]}]}`.
//! Links are named by the hand model's link names; poses are `frame_id` ← hand base link
//! (grasp) and `frame_id` ← body (bodies), quaternions `[x, y, z, w]`. `generation`,
//! `store_id` and `grasp_id` (docs/protocol.md "Grasp id") are null where no store is involved
//! (`plan`), `store_id` also while the store records no identity.

use graspdb_schema::grasp::{BodyPose, Contact, Grasp};
use graspdb_schema::hand::HandModel;
use graspdb_schema::pose::Pose;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The whole reply for one object and hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspsJson {
    pub object: String,
    pub object_scale: f64,
    pub hand: String,
    /// Store generation the grasps come from.
    pub generation: Option<u64>,
    /// The store's identity, when it records one.
    pub store_id: Option<String>,
    /// The frame every pose, contact and direction is given in: the object's (named like the
    /// object) or `"world"` under an object pose.
    pub frame_id: String,
    /// The hand's base (root) link: the frame a grasp pose places.
    pub hand_base_link: String,
    pub grasps: Vec<GraspJson>,
}

/// One grasp.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspJson {
    /// 0-based position in this reply.
    pub rank: usize,
    /// The wire id (preshape index · 2³² + position in that preshape's stored list).
    pub grasp_id: Option<u64>,
    pub preshape: String,
    /// Object ← hand root.
    pub pose: Pose,
    /// Joint name → value (rad), couplings applied.
    pub joints: BTreeMap<String, f64>,
    pub dissimilarity: f64,
    pub epsilon: f64,
    pub stable: bool,
    /// Unit approach direction (the hand's palmar direction, docs/protocol.md), when known.
    pub approach: Option<[f64; 3]>,
    pub contacts: Vec<ContactJson>,
    pub bodies: Vec<BodyJson>,
}

/// A contact: point on the object, the object's outward normal, the touching link by name.
pub type ContactJson = Contact<String>;

/// A hand superellipsoid in the object frame (object ← body), its link by name.
pub type BodyJson = BodyPose<String>;

fn link_name(hand: &HandModel, link: u16) -> String {
    hand.links
        .get(link as usize)
        .map(|l| l.name.clone())
        .unwrap_or_else(|| format!("#{link}"))
}

impl GraspJson {
    /// The JSON view of `grasp` of `hand`, at position `rank` in its reply. Joint values past
    /// the model's joints (a mismatched record) are named `#i`.
    pub fn from_grasp(rank: usize, grasp: &Grasp, hand: &HandModel) -> GraspJson {
        let joints = grasp
            .joints
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let name = hand
                    .joints
                    .get(i)
                    .map(|j| j.name.clone())
                    .unwrap_or_else(|| format!("#{i}"));
                (name, *v)
            })
            .collect();
        GraspJson {
            rank,
            grasp_id: None,
            preshape: grasp.preshape.clone(),
            pose: grasp.pose,
            joints,
            dissimilarity: grasp.dissimilarity,
            epsilon: grasp.epsilon,
            stable: grasp.is_stable(),
            approach: None,
            contacts: grasp
                .contacts
                .iter()
                .map(|c| Contact {
                    point: c.point,
                    normal: c.normal,
                    link: link_name(hand, c.link),
                })
                .collect(),
            bodies: grasp
                .bodies
                .iter()
                .map(|b| BodyPose {
                    link: link_name(hand, b.link),
                    pose: b.pose,
                    semi_axes: b.semi_axes,
                    exponents: b.exponents,
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use graspdb_test_records as test_records;

    #[test]
    fn names_links_and_joints() {
        let hand = test_records::duo_hand(&["p"]);
        let g = Grasp {
            placement_rank: 3,
            sample: 7,
            joints: vec![0.5],
            contacts: vec![test_records::contact([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 1)],
            bodies: vec![BodyPose {
                link: 0,
                pose: Pose::IDENTITY,
                semi_axes: [0.01; 3],
                exponents: [1.0, 1.0],
            }],
            ..test_records::grasp("p", true, 0.1, 1.0)
        };
        let j = GraspJson::from_grasp(0, &g, &hand);
        assert_eq!(j.joints.get("j0"), Some(&0.5));
        assert_eq!(j.contacts[0].link, "finger");
        assert_eq!(j.bodies[0].link, "palm");
    }
}
