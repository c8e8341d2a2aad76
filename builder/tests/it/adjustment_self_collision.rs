//! The hand's own links are obstacles (issue 14, design.md final configuration): a finger
//! closes until it touches the object or another link, and a final configuration whose links
//! overlap is refused. A toy hand whose geometry is solved by hand: a fingertip sphere on a
//! circle of radius L about the joint, and a fixed "post" sphere on the same circle, so the
//! angle where they touch is known in closed form. Overlaps are checked from the spheres'
//! centres (2R − |c₁ − c₂|), not with the collision module.

use crate::toy;
use graspdb_builder::adjustment::{ArticulatedHand, FingerOutcome, FingerState};
use graspdb_builder::collision::{HandBody, ObjectModel, SuperellipsoidShape};
use graspdb_builder::pipeline::Rejection;
use graspdb_schema::hand::{HandModel, SelfCollision};
use graspdb_schema::params::{AdjustmentParams, BuildParameters};
use graspdb_schema::JointType;
use graspdb_schema::Pose;
use nalgebra::{Isometry3, Point3, Vector3};

const L: f64 = 0.06; // joint → fingertip centre, and joint → post centre
const R: f64 = 0.01; // radius of the fingertip and of the post
const POST_ANGLE: f64 = 0.8; // the post's angle on the fingertip's circle (rad)

/// Links: 0 palm (no bodies), 1 post (fixed to the palm), 2 finger (revolute about −z at the
/// origin: closing, q > 0, swings the fingertip from (L, 0, 0) to (L cos q, −L sin q, 0)),
/// 3 block (fixed to the palm, `block` m from the post's centre along +z, when present).
struct ToyHand {
    model: HandModel,
    block: Option<f64>,
}

impl ToyHand {
    fn new(allow_post: bool, block: Option<f64>) -> ToyHand {
        let fixed = JointType::Fixed;
        let mut self_collision = SelfCollision::default();
        if allow_post {
            self_collision
                .allow
                .push(graspdb_schema::hand::AllowedPair {
                    links: ["post".into(), "finger".into()],
                });
        }
        let model = toy::model(
            "toy",
            &["palm", "post", "finger", "block"],
            vec![
                toy::joint("post_mount", fixed, "palm", "post", 0.0),
                toy::joint("j", JointType::Revolute, "palm", "finger", 0.0),
                toy::joint("block_mount", fixed, "palm", "block", 0.0),
            ],
            &["j"],
            self_collision,
        );
        ToyHand { model, block }
    }
}

fn post_centre() -> Point3<f64> {
    Point3::new(L * POST_ANGLE.cos(), -L * POST_ANGLE.sin(), 0.0)
}

fn tip_centre(q: f64) -> Point3<f64> {
    Point3::new(L * q.cos(), -L * q.sin(), 0.0)
}

fn sphere(link: u16, c: Point3<f64>) -> HandBody {
    HandBody {
        link,
        pose: Isometry3::translation(c.x, c.y, c.z),
        shape: SuperellipsoidShape {
            semi_axes: [R; 3],
            exponents: [1.0, 1.0],
        },
    }
}

impl ArticulatedHand for ToyHand {
    fn model(&self) -> &HandModel {
        &self.model
    }
    fn apply_couplings(&self, joints: &mut [f64]) {
        joints[0] = 0.0;
        joints[1] = joints[1].clamp(0.0, 1.5);
        joints[2] = 0.0;
    }
    fn root_bodies(&self, joints: &[f64]) -> Vec<HandBody> {
        let mut out = vec![sphere(1, post_centre()), sphere(2, tip_centre(joints[1]))];
        if let Some(d) = self.block {
            out.push(sphere(3, post_centre() + Vector3::new(0.0, 0.0, d)));
        }
        out
    }
}

/// A box far below the hand (the object never touches it here).
fn far_slab() -> ObjectModel {
    ObjectModel::new(&toy::slab([-0.1, -0.5, -0.1], [0.2, -0.3, 0.1]), 0.002).unwrap()
}

/// The angle where the fingertip touches the post: chord 2L·sin(Δ/2) = 2R.
fn touch_angle() -> f64 {
    POST_ANGLE - 2.0 * (R / L).asin()
}

/// Independent overlap of the fingertip and the post at joint value q.
fn overlap(q: f64) -> f64 {
    2.0 * R - (tip_centre(q) - post_centre()).norm()
}

/// The toy hand's finger adjusted from `start` (default parameters), the object far away.
fn close(hand: &ToyHand, start: &[f64]) -> FingerOutcome {
    toy::close_onto(hand, &far_slab(), start)
}

#[test]
fn finger_closing_onto_another_link_stops_where_it_touches_it() {
    let params = AdjustmentParams::default();
    let out = close(&ToyHand::new(false, None), &[0.0, 0.0, 0.0]);
    assert_eq!(out.states, vec![vec![FingerState::Blocked]]);
    let q = out.joints[1];
    let q_star = touch_angle();
    assert!(
        q >= q_star - 1e-12,
        "stopped short: q {q}, touch at {q_star}"
    );
    let d = overlap(q);
    assert!(
        d <= 0.5 * params.penetration_tolerance + 1e-9,
        "overlap {d} at q {q}"
    );
    // Closer than one bisection step of the contact (finger_step / 2⁶ of arc at radius L).
    assert!(
        q - q_star <= params.finger_step / 64.0 + 0.5 * params.penetration_tolerance / R,
        "q {q} far past the touch angle {q_star}"
    );
}

#[test]
fn finger_started_inside_another_link_opens_until_it_only_touches() {
    let params = AdjustmentParams::default();
    let out = close(&ToyHand::new(false, None), &[0.0, POST_ANGLE, 0.0]);
    assert_eq!(out.states, vec![vec![FingerState::Blocked]]);
    let d = overlap(out.joints[1]);
    assert!(
        (-1e-3..=0.5 * params.penetration_tolerance + 1e-9).contains(&d),
        "overlap {d} at q {}",
        out.joints[1]
    );
}

#[test]
fn an_allowed_pair_does_not_stop_the_finger() {
    // The hand file lists post–finger in [[self_collision.allow]]: they may overlap, so the
    // finger closes through the post to its limit.
    let out = close(&ToyHand::new(true, None), &[0.0, 0.0, 0.0]);
    assert_eq!(out.states, vec![vec![FingerState::FreeAtLimit]]);
    assert_eq!(out.joints[1], 1.5);
}

fn finish(hand: &ToyHand) -> Result<graspdb_schema::Grasp, Rejection> {
    toy::finish_placement(
        hand,
        &far_slab(),
        ("p", &[0.0, 0.0, 0.0]),
        Pose::IDENTITY,
        (Point3::new(0.0, -0.3, 0.0), Vector3::y()),
        &BuildParameters::default(),
    )
}

/// What broke: final grasps kept the SAH thumb 15 mm inside the forefinger, because nothing
/// checked the hand against itself after the adjustment. Two links that no finger moves (so
/// no adjustment can separate them) overlapping by 5 mm: the placement is refused, naming
/// them; at 0.3 mm (within the 0.5 mm limit) the grasp is kept.
#[test]
fn self_colliding_final_configuration_is_refused_naming_the_pair() {
    // Block and post 2R − 5 mm apart: 5 mm overlap.
    let err = finish(&ToyHand::new(false, Some(2.0 * R - 0.005))).unwrap_err();
    assert_eq!(
        err,
        Rejection::SelfCollision("post".into(), "block".into()),
        "{err}"
    );
    assert!(err.to_string().contains("\"post\"") && err.to_string().contains("\"block\""));
    let g = finish(&ToyHand::new(false, Some(2.0 * R - 0.0003))).expect("0.3 mm is allowed");
    // The finger stopped on the post, and the returned bodies show it.
    let tip = g.bodies.iter().find(|b| b.link == 2).unwrap();
    let c = Point3::from(tip.pose.translation);
    assert!((c - post_centre()).norm() >= 2.0 * R - 0.0005 - 1e-9);
}
