//! What the adjustment tests' toy hands share: a box to close onto, the model of a hand whose
//! bodies the test poses itself (its geometry solved by hand), its joints about −z, and the
//! two calls they make: close the fingers with the hand at the origin, and finish one
//! top-ranked placement.

use graspdb_builder::adjustment::{adjust_fingers, ArticulatedHand, FingerOutcome, HandStructure};
use graspdb_builder::collision::ObjectModel;
use graspdb_builder::mesh::{cuboid_surface, SurfaceMesh};
use graspdb_builder::pipeline::{final_configuration, Candidate, Rejection};
use graspdb_schema::grasp::HandPlacement;
use graspdb_schema::hand::{ContactZone, Finger, HandModel, Joint, Link, SelfCollision};
use graspdb_schema::params::{AdjustmentParams, BuildParameters};
use graspdb_schema::Grasp;
use graspdb_schema::{JointType, Pose};
use nalgebra::{Isometry3, Point3, Vector3};

/// The closed box [lo, hi], outward, 12 triangles.
pub fn slab(lo: [f64; 3], hi: [f64; 3]) -> SurfaceMesh {
    let (corners, triangles) = cuboid_surface(lo, hi);
    let m = SurfaceMesh::new(corners, triangles);
    assert!(m.signed_volume() > 0.0);
    m
}

/// A joint about −z (closing, q > 0, swings a finger in the xy plane from +x towards −y),
/// `x` along +x from its parent.
pub fn joint(name: &str, kind: JointType, parent: &str, child: &str, x: f64) -> Joint {
    Joint {
        name: name.into(),
        kind,
        parent: parent.into(),
        child: child.into(),
        origin: Pose {
            translation: [x, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        },
        axis: [0.0, 0.0, -1.0],
        limits: if kind == JointType::Fixed {
            [0.0, 0.0]
        } else {
            [0.0, 1.5]
        },
        mimic: None,
    }
}

/// The model of a toy hand: bodiless links (the test's `root_bodies` poses the bodies), root
/// `palm` (the first link), one finger `f` of `finger` joints, the contact zone on the palm
/// facing −y, no preshapes.
pub fn model(
    name: &str,
    links: &[&str],
    joints: Vec<Joint>,
    finger: &[&str],
    self_collision: SelfCollision,
) -> HandModel {
    HandModel {
        name: name.into(),
        description: String::new(),
        root: links[0].into(),
        links: links
            .iter()
            .map(|n| Link {
                name: (*n).into(),
                bodies: vec![],
            })
            .collect(),
        joints,
        fingers: vec![Finger {
            name: "f".into(),
            joints: finger.iter().map(|j| (*j).into()).collect(),
            closes: Default::default(),
        }],
        preshapes: vec![],
        contact_zone: ContactZone {
            link: "palm".into(),
            point: [0.0; 3],
            palmar: [0.0, -1.0, 0.0],
        },
        self_collision,
    }
}

/// `hand`'s fingers adjusted from `start` against `object`, the hand at the origin, with the
/// default parameters.
pub fn close_onto(
    hand: &impl ArticulatedHand,
    object: &ObjectModel,
    start: &[f64],
) -> FingerOutcome {
    let structure = HandStructure::new(hand.model()).unwrap();
    adjust_fingers(
        hand,
        &structure,
        object,
        &Isometry3::identity(),
        start,
        &AdjustmentParams::default(),
    )
}

/// The final configuration of `hand` placed at `pose` from `preshape`: the top-ranked
/// placement (rank 0, zero scores) of sample 0, pivoting about `pivot` and retreating along
/// `retreat`.
pub fn finish_placement(
    hand: &impl ArticulatedHand,
    object: &ObjectModel,
    preshape: (&str, &[f64]),
    pose: Pose,
    (pivot, retreat): (Point3<f64>, Vector3<f64>),
    params: &BuildParameters,
) -> Result<Grasp, Rejection> {
    let structure = HandStructure::new(hand.model()).unwrap();
    let placement = HandPlacement {
        sample: 0,
        pose,
        dissimilarity: 0.0,
        shape_index: 0.0,
        symmetry_distance: 0.0,
    };
    let candidate = Candidate {
        placement: &placement,
        rank: 0,
        pivot,
        retreat,
    };
    final_configuration(
        hand,
        &structure,
        object,
        preshape,
        &candidate,
        params,
        &Default::default(),
    )
}
