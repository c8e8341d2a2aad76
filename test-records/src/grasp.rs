//! Grasps and grasp sets.

use graspdb_schema::store_records::GraspSet;
use graspdb_schema::{Contact, Grasp, Pose};

/// A grasp of `preshape` at the identity pose, sample and placement rank 0, with no joint
/// values, contacts or bodies, and the given quality.
pub fn grasp(preshape: &str, stable: bool, epsilon: f64, dissimilarity: f64) -> Grasp {
    Grasp {
        preshape: preshape.into(),
        placement_rank: 0,
        sample: 0,
        pose: Pose::IDENTITY,
        joints: vec![],
        dissimilarity,
        epsilon,
        stable,
        contacts: vec![],
        bodies: vec![],
    }
}

/// A contact of hand link `link` at `point` with the object's outward normal `normal`.
pub fn contact(point: [f64; 3], normal: [f64; 3], link: u16) -> Contact {
    Contact {
        point,
        normal,
        link,
    }
}

/// The grasps of (object, hand, preshape), with no reasons, input hash 0 and no timings.
pub fn grasp_set(object: &str, hand: &str, preshape: &str, grasps: Vec<Grasp>) -> GraspSet {
    GraspSet {
        object: object.into(),
        hand: hand.into(),
        preshape: preshape.into(),
        grasps,
        reasons: vec![],
        input_hash: 0,
        timings: Default::default(),
    }
}
