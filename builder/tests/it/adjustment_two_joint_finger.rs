//! Regression: a proximal joint already at its opening limit, kept penetrating only because its
//! distal joint is curled into the object, used to end `Penetrating` although opening the
//! distal joint frees the whole finger, so the placement was rejected ("a finger penetrates the
//! object even opened to its limit"). The finger must now end free and in contact, at the
//! analytic contact angle.

use graspdb_builder::adjustment::{adjust_fingers, ArticulatedHand, FingerState, HandStructure};
use graspdb_builder::collision::{HandBody, ObjectModel, SuperellipsoidShape};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::hand::{ContactZone, Finger, HandModel, Joint, Link};
use graspdb_schema::params::AdjustmentParams;
use graspdb_schema::Pose;
use nalgebra::{Isometry3, Point3, Vector3};

const L1: f64 = 0.04; // proximal joint → distal joint
const L2: f64 = 0.03; // distal joint → fingertip centre
const R: f64 = 0.01; // fingertip sphere radius
const H: f64 = 0.02; // slab top at y = −H

/// Two revolute joints about −z in the xy plane: closing (q > 0) swings the finger down.
struct TwoJointFinger {
    model: HandModel,
}

fn joint(name: &str, parent: &str, child: &str, x: f64) -> Joint {
    Joint {
        name: name.into(),
        kind: graspdb_schema::JointType::Revolute,
        parent: parent.into(),
        child: child.into(),
        origin: Pose {
            translation: [x, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        },
        axis: [0.0, 0.0, -1.0],
        limits: [0.0, 1.5],
        mimic: None,
    }
}

impl TwoJointFinger {
    fn new() -> Self {
        let link = |n: &str| Link {
            name: n.into(),
            bodies: vec![],
        };
        TwoJointFinger {
            model: HandModel {
                name: "two".into(),
                description: String::new(),
                root: "palm".into(),
                links: vec![link("palm"), link("prox"), link("dist")],
                joints: vec![
                    joint("j1", "palm", "prox", 0.0),
                    joint("j2", "prox", "dist", L1),
                ],
                fingers: vec![Finger {
                    name: "f".into(),
                    joints: vec!["j1".into(), "j2".into()],
                    closes: Default::default(),
                }],
                preshapes: vec![],
                contact_zone: ContactZone {
                    link: "palm".into(),
                    point: [0.0; 3],
                    palmar: [0.0, -1.0, 0.0],
                },
                self_collision: Default::default(),
            },
        }
    }
}

fn rz(q: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::new(0.0, 0.0, -q))
}

impl ArticulatedHand for TwoJointFinger {
    fn model(&self) -> &HandModel {
        &self.model
    }
    fn apply_couplings(&self, joints: &mut [f64]) {
        for q in joints.iter_mut() {
            *q = q.clamp(0.0, 1.5);
        }
    }
    fn root_bodies(&self, joints: &[f64]) -> Vec<HandBody> {
        let (q1, q2) = (joints[0], joints[1]);
        let sphere = |r: f64| SuperellipsoidShape {
            semi_axes: [r; 3],
            exponents: [1.0, 1.0],
        };
        vec![
            HandBody {
                link: 1,
                pose: rz(q1) * Isometry3::translation(L1 / 2.0, 0.0, 0.0),
                shape: sphere(0.005),
            },
            HandBody {
                link: 2,
                pose: rz(q1)
                    * Isometry3::translation(L1, 0.0, 0.0)
                    * rz(q2)
                    * Isometry3::translation(L2, 0.0, 0.0),
                shape: sphere(R),
            },
        ]
    }
}

/// The closed box [lo, hi], outward.
fn slab(lo: [f64; 3], hi: [f64; 3]) -> SurfaceMesh {
    let c = |i: usize| {
        Point3::new(
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        )
    };
    let triangles = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    let m = SurfaceMesh::new((0..8).map(c).collect(), triangles);
    assert!(m.signed_volume() > 0.0);
    m
}

#[test]
fn curled_distal_joint_no_longer_rejects_a_proximal_joint_at_its_limit() {
    let hand = TwoJointFinger::new();
    let structure = HandStructure::new(hand.model()).unwrap();
    let object = ObjectModel::new(&slab([-0.1, -0.2, -0.1], [0.2, -H, 0.1]), 0.002).unwrap();
    let params = AdjustmentParams::default();
    // j1 at its opening limit 0, j2 curled to 1.5: the fingertip sits ~2 cm deep in the slab.
    let out = adjust_fingers(
        &hand,
        &structure,
        &object,
        &Isometry3::identity(),
        &[0.0, 1.5],
        &params,
    );
    assert!(!out.penetrating(), "{:?}", out.states);
    assert_eq!(
        out.states,
        vec![vec![FingerState::Contact, FingerState::Contact]]
    );
    let (q1, q2) = (out.joints[0], out.joints[1]);
    // Fingertip depth below the slab top, analytically from the joint angles.
    let depth = L1 * q1.sin() + L2 * (q1 + q2).sin() - (H - R);
    assert!(
        (-0.0005..=params.penetration_tolerance).contains(&depth),
        "depth {depth} at q = ({q1}, {q2})"
    );
    // With j2 straight, contact is at sin q1 = (H − R)/(L1 + L2); j2 then closes only within
    // one bisection-refined step of it.
    let q1_contact = ((H - R) / (L1 + L2)).asin();
    assert!(
        (q1 + q2 - q1_contact).abs() < 0.01 && q1 <= q1_contact + 0.01,
        "q = ({q1}, {q2}), analytic {q1_contact}"
    );
}
