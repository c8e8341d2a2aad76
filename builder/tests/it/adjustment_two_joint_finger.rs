//! Regression: a proximal joint already at its opening limit, kept penetrating only because its
//! distal joint is curled into the object, used to end `Penetrating` although opening the
//! distal joint frees the whole finger, so the placement was rejected ("a finger penetrates the
//! object even opened to its limit"). The finger must now end free and in contact, at the
//! analytic contact angle.

use crate::toy::{self, slab};
use graspdb_builder::adjustment::{ArticulatedHand, FingerState};
use graspdb_builder::collision::{HandBody, ObjectModel, SuperellipsoidShape};
use graspdb_schema::hand::HandModel;
use graspdb_schema::params::AdjustmentParams;
use graspdb_schema::JointType;
use nalgebra::{Isometry3, Vector3};

const L1: f64 = 0.04; // proximal joint → distal joint
const L2: f64 = 0.03; // distal joint → fingertip centre
const R: f64 = 0.01; // fingertip sphere radius
const H: f64 = 0.02; // slab top at y = −H

/// Two revolute joints about −z in the xy plane: closing (q > 0) swings the finger down.
struct TwoJointFinger {
    model: HandModel,
}

impl TwoJointFinger {
    fn new() -> Self {
        TwoJointFinger {
            model: toy::model(
                "two",
                &["palm", "prox", "dist"],
                vec![
                    toy::joint("j1", JointType::Revolute, "palm", "prox", 0.0),
                    toy::joint("j2", JointType::Revolute, "prox", "dist", L1),
                ],
                &["j1", "j2"],
                Default::default(),
            ),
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

#[test]
fn curled_distal_joint_no_longer_rejects_a_proximal_joint_at_its_limit() {
    let hand = TwoJointFinger::new();
    let object = ObjectModel::new(&slab([-0.1, -0.2, -0.1], [0.2, -H, 0.1]), 0.002).unwrap();
    let params = AdjustmentParams::default();
    // j1 at its opening limit 0, j2 curled to 1.5: the fingertip sits ~2 cm deep in the slab.
    let out = toy::close_onto(&hand, &object, &[0.0, 1.5]);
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
