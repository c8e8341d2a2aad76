//! Parallel-jaw centring: where the final configuration puts a parallel gripper's palm so that
//! both jaws touch. The paper's hand (§V-A) has independent fingers, each closing until it
//! touches; a parallel jaw is one actuated joint driving two fingers in opposite directions
//! along one axis (the Franka hand's `finger_joint1` follows `finger_joint2`), so closing it
//! where matching placed the palm stops when the first jaw touches, the other in the air, and
//! the grasp has all its contacts on one side (ε = 0). A real gripper closes on an object
//! between its jaws because the arm places it centred (or its compliance centres it), so the
//! palm is slid along the jaw axis by the amount that makes both jaws touch at the same
//! opening, computed from where each jaw alone would touch:
//!
//! jaw A touches at closing coordinate `c_A` and moves `r_A` metres along `û` per unit of it;
//! jaw B touches at `c_B` and moves `r_B` along `−û`. Sliding the palm by `s·û` moves A on
//! towards its contact and B away from its own, so they touch at `c_A − s/r_A` and
//! `c_B + s/r_B`: equal for `s = (c_A − c_B) / (1/r_A + 1/r_B)`. The slide is exact, not a
//! search: the palm's translation along `û` and the jaws' own motion are the same motion for
//! each jaw. It is kept only when the palm stays penetration-free there.

use super::fingers::{adjust_joint, FingerState, JointInFinger};
use super::{links_penetration, ArticulatedHand, HandAtObject, HandStructure};
use graspdb_schema::hand::JointType;
use nalgebra::{Isometry3, Point3, Translation3, Vector3};

/// Two displacement directions count as one axis when their unit vectors' cross product is
/// below this (0.06°).
const PARALLEL: f64 = 1e-3;

/// A finger that is a parallel jaw: one prismatic joint moving two groups of links in opposite
/// directions along one axis, without turning them.
#[derive(Debug, Clone, PartialEq)]
pub struct ParallelJaw {
    /// Its actuated joint.
    pub joint: usize,
    /// Links of jaw A and of jaw B, by link index.
    pub sides: [Vec<bool>; 2],
    /// Unit direction (hand-root frame) in which jaw A moves as the jaw closes; B moves along
    /// its opposite.
    pub axis: Vector3<f64>,
    /// Metres each jaw moves per unit of the joint's closing coordinate.
    pub rates: [f64; 2],
}

/// Where a parallel jaw holds an object, in the hand-root frame with the jaw fully open: what
/// [`crate::matching::antipodal`] places on an object's antipodal point pairs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawGrip {
    /// Unit direction in which jaw A closes ([`ParallelJaw::axis`]).
    pub axis: Vector3<f64>,
    /// Unit direction from the hand root's origin towards the grip centre, perpendicular to
    /// `axis`: how the palm approaches.
    pub approach: Vector3<f64>,
    /// The point midway between the open jaws' inner faces, level with the contact zone's
    /// anchor: where the middle of a held object's chord goes.
    pub centre: Point3<f64>,
    /// Distance between the open jaws' inner faces along `axis` (m): the widest chord the jaw
    /// can close on.
    pub width: f64,
}

impl ParallelJaw {
    /// The parallel jaws among `structure`'s fingers, found from the forward kinematics at
    /// `joints`: a finger with one prismatic joint whose moving bodies all translate, in two
    /// opposite directions along one axis.
    pub fn find(
        hand: &impl ArticulatedHand,
        structure: &HandStructure,
        joints: &[f64],
    ) -> Vec<ParallelJaw> {
        structure
            .fingers
            .iter()
            .filter_map(|(_, finger_joints)| match finger_joints.as_slice() {
                &[j] => Self::of_joint(hand, structure, joints, j),
                _ => None,
            })
            .collect()
    }

    fn of_joint(
        hand: &impl ArticulatedHand,
        structure: &HandStructure,
        joints: &[f64],
        j: usize,
    ) -> Option<ParallelJaw> {
        if hand.model().joints.get(j)?.kind != JointType::Prismatic {
            return None;
        }
        let &[lo, hi] = structure.limits.get(j)?;
        let sign = *structure.closing_sign.get(j)?;
        let moves = structure.moves.get(j)?;
        let mut q0 = joints.to_vec();
        hand.apply_couplings(&mut q0);
        let v0 = *q0.get(j)?;
        // A step inside the limits, in the closing direction where there is room.
        let room = 0.25 * (hi - lo);
        if room <= 0.0 {
            return None;
        }
        let towards_hi = if v0 + room <= hi { room } else { -room };
        let mut q1 = q0.clone();
        q1[j] = v0 + towards_hi;
        hand.apply_couplings(&mut q1);
        let dc = sign * (q1[j] - q0[j]);
        if dc.abs() < 1e-12 {
            return None;
        }
        let before = hand.root_bodies(&q0);
        let after = hand.root_bodies(&q1);
        let mut sides = [vec![false; moves.len()], vec![false; moves.len()]];
        let mut axis: Option<Vector3<f64>> = None;
        let mut rates: [Option<f64>; 2] = [None, None];
        for (b0, b1) in before.iter().zip(&after) {
            let l = usize::from(b0.link);
            if !moves.get(l).copied().unwrap_or(false) {
                continue;
            }
            if b0.pose.rotation.angle_to(&b1.pose.rotation) > PARALLEL {
                return None;
            }
            let d = (b1.pose.translation.vector - b0.pose.translation.vector) / dc;
            let rate = d.norm();
            if rate < 1e-9 {
                return None;
            }
            let u = *axis.get_or_insert(d / rate);
            if u.cross(&(d / rate)).norm() > PARALLEL {
                return None;
            }
            let side = usize::from(u.dot(&d) < 0.0);
            match rates[side] {
                Some(r) if (r - rate).abs() > 1e-6 * r => return None,
                _ => rates[side] = Some(rate),
            }
            sides[side][l] = true;
        }
        Some(ParallelJaw {
            joint: j,
            sides,
            axis: axis?,
            rates: [rates[0]?, rates[1]?],
        })
    }

    /// Where the jaw holds an object, in the hand-root frame, with the hand fully open
    /// ([`JawGrip`]); `None` when the open jaws leave no gap or the grip centre lies on the
    /// jaw axis through the root's origin (no approach direction).
    pub fn grip(
        &self,
        hand: &impl ArticulatedHand,
        structure: &HandStructure,
        joints: &[f64],
        anchor: &Point3<f64>,
    ) -> Option<JawGrip> {
        let bodies = hand.root_bodies(&structure.opened(hand, joints));
        let on = |mask: &[bool], l: u16| mask.get(usize::from(l)).copied().unwrap_or(false);
        let u = self.axis;
        // Jaw A closes along +u, so its inner face is its bodies' furthest point along u; jaw
        // B's is its bodies' furthest along −u.
        let a_inner = bodies
            .iter()
            .filter(|b| on(&self.sides[0], b.link))
            .map(|b| b.reach(&u))
            .fold(f64::NEG_INFINITY, f64::max);
        let b_inner = bodies
            .iter()
            .filter(|b| on(&self.sides[1], b.link))
            .map(|b| -b.reach(&-u))
            .fold(f64::INFINITY, f64::min);
        let width = b_inner - a_inner;
        if !(width > 0.0 && width.is_finite()) {
            return None;
        }
        let centre = anchor + u * (0.5 * (a_inner + b_inner) - anchor.coords.dot(&u));
        // From the root frame's origin, the description's wrist or flange (the Franka's
        // `hand` frame is the flange, its z the approach), not from the fitted palm bodies,
        // whose centroid is wherever the fit put it.
        let approach = centre.coords - u * centre.coords.dot(&u);
        let approach = approach.try_normalize(1e-9)?;
        Some(JawGrip {
            axis: u,
            approach,
            centre,
            width,
        })
    }

    /// The palm slide `s` (metres along [`Self::axis`]) after which both jaws touch at once,
    /// given the closing coordinates `c` at which jaw A and jaw B alone touch.
    pub fn slide(&self, c: [f64; 2]) -> f64 {
        (c[0] - c[1]) / (1.0 / self.rates[0] + 1.0 / self.rates[1])
    }
}

/// Object ← root `pose` slid along each parallel jaw's axis so that both of its jaws touch the
/// object at the same opening (module doc), starting from the preshape `joints`. A jaw of
/// which a side touches nothing (it closes free, meets the other jaw, or cannot open out of
/// the object) is left where matching put it, as is one whose slide would make the palm
/// penetrate.
pub fn centre_parallel_jaws<H: ArticulatedHand>(
    at: &HandAtObject<'_, H>,
    pose: &Isometry3<f64>,
    joints: &[f64],
) -> Isometry3<f64> {
    let (hand, structure) = (at.hand, at.structure);
    let tol = super::free_threshold(at.params);
    let mut pose = *pose;
    for jaw in ParallelJaw::find(hand, structure, joints) {
        let sign = structure
            .closing_sign
            .get(jaw.joint)
            .copied()
            .unwrap_or(1.0);
        let finger_joints = [jaw.joint];
        let mut touch = [None, None];
        for (side, links) in jaw.sides.iter().enumerate() {
            let mut q = joints.to_vec();
            hand.apply_couplings(&mut q);
            let joint = JointInFinger {
                finger_joints: &finger_joints,
                index: 0,
            };
            let state = adjust_joint(at, &pose, &mut q, joint, links, &mut 0);
            if state == Some(FingerState::Contact) {
                touch[side] = q.get(jaw.joint).map(|v| sign * v);
            }
        }
        let [Some(a), Some(b)] = touch else {
            continue;
        };
        let slid = pose * Translation3::from(jaw.axis * jaw.slide([a, b]));
        if links_penetration(hand, at.object, &slid, joints, &structure.palm_links, tol) <= tol {
            pose = slid;
        }
    }
    pose
}
