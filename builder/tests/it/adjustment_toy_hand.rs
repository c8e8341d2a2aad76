//! Palm and finger adjustment on a one-finger hand whose kinematics are solved by hand, against
//! a flat slab, checked against the contact angle derived analytically and by an independent
//! penetration check (dense points against each body's own inside-outside function).

use crate::toy::{self, slab};
use graspdb_builder::adjustment::{
    adjust_fingers, adjust_palm, palm_neighbourhood, ArticulatedHand, FingerState, HandStructure,
    PalmStart,
};
use graspdb_builder::collision::{HandBody, ObjectModel, SuperellipsoidShape};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::hand::HandModel;
use graspdb_schema::params::AdjustmentParams;
use graspdb_schema::JointType;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

const L: f64 = 0.06; // joint → fingertip centre
const R: f64 = 0.01; // fingertip sphere radius
const H: f64 = 0.03; // slab top at y = −H (root frame)
const PALM: [f64; 3] = [0.04, 0.01, 0.04];

/// Palm: a rounded box at the origin. One revolute joint at the origin about −z, so closing
/// (q > 0) swings the fingertip sphere from (L, 0, 0) down to (L cos q, −L sin q, 0).
struct ToyHand {
    model: HandModel,
}

impl ToyHand {
    fn new() -> ToyHand {
        let model = toy::model(
            "toy",
            &["palm", "finger"],
            vec![toy::joint("j", JointType::Revolute, "palm", "finger", 0.0)],
            &["j"],
            Default::default(),
        );
        ToyHand { model }
    }
}

impl ArticulatedHand for ToyHand {
    fn model(&self) -> &HandModel {
        &self.model
    }
    fn apply_couplings(&self, joints: &mut [f64]) {
        joints[0] = joints[0].clamp(0.0, 1.5);
    }
    fn root_bodies(&self, joints: &[f64]) -> Vec<HandBody> {
        let q = joints[0];
        vec![
            HandBody {
                link: 0,
                pose: Isometry3::identity(),
                shape: SuperellipsoidShape {
                    semi_axes: PALM,
                    exponents: [0.3, 0.3],
                },
            },
            HandBody {
                link: 1,
                pose: Isometry3::translation(L * q.cos(), -L * q.sin(), 0.0),
                shape: SuperellipsoidShape {
                    semi_axes: [R; 3],
                    exponents: [1.0, 1.0],
                },
            },
        ]
    }
}

fn slab_below() -> SurfaceMesh {
    slab([-0.1, -0.2, -0.1], [0.2, -H, 0.1])
}

/// Independent check: the deepest point of the slab's top face (sampled on a 0.2 mm grid
/// where the body can reach) inside body `b`, by the body's own F and the exact sphere/box
/// depth — not the collision module's code.
fn true_depth(b: &HandBody, pose: &Isometry3<f64>) -> f64 {
    let inv = (pose * b.pose).inverse();
    let [a1, a2, a3] = b.shape.semi_axes;
    let [e1, e2] = b.shape.exponents;
    let f = |p: &Point3<f64>| {
        ((p.x / a1).abs().powf(2.0 / e2) + (p.y / a2).abs().powf(2.0 / e2)).powf(e2 / e1)
            + (p.z / a3).abs().powf(2.0 / e1)
    };
    let centre = pose * b.pose * Point3::origin();
    let reach = a1.max(a2).max(a3) * 1.8;
    let mut worst: f64 = 0.0;
    let n = (2.0 * reach / 0.0002) as i64;
    for i in 0..=n {
        for k in 0..=n {
            let p = Point3::new(
                centre.x - reach + i as f64 * 0.0002,
                -H,
                centre.z - reach + k as f64 * 0.0002,
            );
            let pb = inv * p;
            let fv = f(&pb);
            if fv < 1.0 {
                // Radial depth |p|(F^(−ε1/2) − 1), the same measure design.md's truth uses.
                worst = worst.max(pb.coords.norm() * (fv.powf(-e1 / 2.0) - 1.0));
            }
        }
    }
    worst
}

#[test]
fn finger_closes_to_the_analytic_contact_angle() {
    let hand = ToyHand::new();
    let structure = HandStructure::new(hand.model()).unwrap();
    assert_eq!(structure.palm_links, vec![true, false]);
    let object = ObjectModel::new(&slab_below(), 0.002).unwrap();
    let params = AdjustmentParams::default();
    let pose = Isometry3::identity();
    let out = adjust_fingers(&hand, &structure, &object, &pose, &[0.0], &params);
    assert_eq!(out.states, vec![vec![FingerState::Contact]]);
    let q = out.joints[0];
    // Sphere bottom at −L sin q − R meets the slab top −H at q* = asin((H − R)/L).
    let q_star = ((H - R) / L).asin();
    let depth = L * q.sin() - (H - R);
    assert!(q >= q_star, "q = {q}, q* = {q_star}");
    assert!(depth <= params.penetration_tolerance, "true depth {depth}");
    assert!(
        depth >= 0.1 * params.penetration_tolerance,
        "stopped short: depth {depth}"
    );
    for b in hand.root_bodies(&out.joints) {
        assert!(true_depth(&b, &pose) <= params.penetration_tolerance);
    }
}

#[test]
fn penetrating_finger_is_opened_and_limits_hold() {
    let hand = ToyHand::new();
    let object = ObjectModel::new(&slab_below(), 0.002).unwrap();
    let params = AdjustmentParams::default();
    // Start deep in the slab (q = 0.6: sphere bottom at −0.044).
    let out = toy::close_onto(&hand, &object, &[0.6]);
    assert_eq!(out.states, vec![vec![FingerState::Contact]]);
    let depth = L * out.joints[0].sin() - (H - R);
    assert!(
        (0.0..=params.penetration_tolerance).contains(&depth),
        "{depth}"
    );
    // With the slab far away the finger closes to its limit, never beyond.
    let far = ObjectModel::new(&slab([-0.1, -0.5, -0.1], [0.2, -0.3, 0.1]), 0.002).unwrap();
    let out = toy::close_onto(&hand, &far, &[0.0]);
    assert_eq!(out.states, vec![vec![FingerState::FreeAtLimit]]);
    assert_eq!(out.joints[0], 1.5);
}

#[test]
fn palm_backs_out_of_the_slab_by_the_closest_pose() {
    let hand = ToyHand::new();
    let structure = HandStructure::new(hand.model()).unwrap();
    let object = ObjectModel::new(&slab_below(), 0.002).unwrap();
    let params = AdjustmentParams::default();
    // Palm pushed 5 mm into the slab (bottom at −H − 5 mm).
    let push = 0.005 + H - PALM[1];
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, -push, 0.0),
        UnitQuaternion::identity(),
    );
    let pivot = Point3::new(0.0, -H - 0.005, 0.0);
    let hood = palm_neighbourhood(&params, &Vector3::y());
    assert_eq!(hood.len(), params.palm_samples as usize + 17);
    assert!(hood.windows(2).all(|w| w[0].distance <= w[1].distance));
    let start = PalmStart {
        pose,
        pivot,
        joints: &[0.0],
    };
    let out = adjust_palm(&hand, &structure, &object, &start, &hood, &params).expect("a free pose");
    // It must lift the palm by ~5 mm (less the tolerance), so d ≥ 4.5 mm, and no sample
    // closer than the one returned is free (they are tried in order of d).
    assert!(out.sample.distance >= 0.0045, "{:?}", out.sample);
    assert!(out.sample.distance <= 0.0063, "{:?}", out.sample);
    for b in hand.root_bodies(&[0.0]) {
        assert!(
            true_depth(&b, &out.pose) <= params.penetration_tolerance,
            "{b:?}"
        );
    }
    // Already free: the placement itself is kept.
    let free = Isometry3::identity();
    let start = PalmStart {
        pose: free,
        pivot: Point3::new(0.0, -H, 0.0),
        joints: &[0.0],
    };
    let out = adjust_palm(&hand, &structure, &object, &start, &hood, &params).unwrap();
    assert_eq!(out.tested, 1);
    assert_eq!(out.pose, free);
}

/// A body wholly inside the object has no surface point in it; the inside test still flags it.
#[test]
fn body_wholly_inside_counts_as_penetrating() {
    let object = ObjectModel::new(&slab_below(), 0.002).unwrap();
    let b = HandBody {
        link: 0,
        pose: Isometry3::translation(0.05, -0.1, 0.0),
        shape: SuperellipsoidShape {
            semi_axes: [R; 3],
            exponents: [1.0, 1.0],
        },
    };
    let d = graspdb_builder::collision::body_penetration(&object, &b, f64::INFINITY);
    // Centre 70 mm below the top face: depth ≥ 70 mm + R.
    assert!(d >= 0.07 + R - 1e-9, "{d}");
}
