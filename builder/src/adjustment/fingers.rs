//! Finger adjustment (paper §V-A): finger by finger, each actuated joint from proximal to
//! distal. A joint whose moving links (its subtree, with coupled joints) penetrate is opened
//! in steps of `finger_step` until they are free; a free one is closed in steps until the
//! next step would penetrate, and the contact angle is then refined by bisection, so the
//! links end touching with depth ≤ `penetration_tolerance`; or the joint reaches its limit
//! free. "Penetrate" means the object or another link of the hand that the moving links must
//! stay apart from ([`super::links_obstacle_depth`]): a real finger stops where it meets the
//! object or another finger, so a thumb closing across the forefinger stops on it
//! ([`FingerState::Blocked`]) instead of passing through. A joint still penetrating at its opening limit is retried with the finger's distal
//! joints opened to their limits as well (its moving links include theirs), closing it again
//! from its limit. Every value set goes through the hand's couplings and is clamped into the
//! limits. Everything runs in each joint's closing coordinate, sign·q, so a finger that
//! closes by decreasing its values (a jaw whose 0 is closed) is adjusted alike; a prismatic
//! joint steps `finger_step` × [`super::PRISMATIC_STEP_PER_RADIAN`] metres.

use super::{links_obstacle_depth, ArticulatedHand, HandAtObject, HandStructure};
use crate::collision::ObjectModel;
use graspdb_schema::params::AdjustmentParams;
use nalgebra::Isometry3;

/// Bisection steps that refine a contact angle (step / 2⁶ ≈ 0.02°).
const BISECTIONS: usize = 6;

/// How a joint ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FingerState {
    /// Touching the object with depth ≤ tolerance.
    Contact,
    /// Stopped by another link of the hand (not the object), overlap ≤ tolerance.
    Blocked,
    /// Closed to its upper limit without touching.
    FreeAtLimit,
    /// Still penetrating (the object or another link) at its opening limit.
    Penetrating,
}

/// The finger adjustment's result.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerOutcome {
    /// Joint values, couplings applied.
    pub joints: Vec<f64>,
    /// Per finger, per actuated joint (structure order).
    pub states: Vec<Vec<FingerState>>,
    /// Penetration evaluations performed.
    pub evaluations: usize,
}

impl FingerOutcome {
    /// True when some joint stayed penetrating.
    pub fn penetrating(&self) -> bool {
        self.states
            .iter()
            .flatten()
            .any(|s| *s == FingerState::Penetrating)
    }

    /// True when at least one joint ended in contact.
    pub fn any_contact(&self) -> bool {
        self.states
            .iter()
            .flatten()
            .any(|s| *s == FingerState::Contact)
    }
}

/// One joint moved in its closing coordinate (sign · value grows as the finger closes) within
/// [lower, upper], in steps of `step`, against the penetration depth `pen` compared with
/// `tol`.
struct Sweep<'h, H, P> {
    hand: &'h H,
    joint: usize,
    sign: f64,
    lower: f64,
    upper: f64,
    step: f64,
    tol: f64,
    pen: P,
}

impl<H: ArticulatedHand, P: FnMut(&[f64]) -> f64> Sweep<'_, H, P> {
    /// Sets the joint to the closing coordinate `value`, couplings applied.
    fn set(&self, q: &mut [f64], value: f64) {
        if let Some(v) = q.get_mut(self.joint) {
            *v = self.sign * value;
        }
        self.hand.apply_couplings(q);
    }

    /// Whether the links penetrate at `q`.
    fn deep(&mut self, q: &[f64]) -> bool {
        (self.pen)(q) > self.tol
    }

    /// Refines the joint between a free value and a penetrating one by bisection and leaves
    /// it at the free end, the closest tested value at which the links do not penetrate
    /// (zero-depth contact).
    fn settle(&mut self, q: &mut [f64], mut free: f64, mut deep: f64) -> FingerState {
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (free + deep);
            self.set(q, mid);
            if self.deep(q) {
                deep = mid;
            } else {
                free = mid;
            }
        }
        self.set(q, free);
        FingerState::Contact
    }

    /// Opens the penetrating joint from `start` in steps until free, then refines towards
    /// the contact; `Penetrating` (left at `lower`) when it still penetrates at its limit.
    fn open_until_free(&mut self, q: &mut [f64], start: f64) -> FingerState {
        let mut deep = start;
        loop {
            let next = (deep - self.step).max(self.lower);
            self.set(q, next);
            if !self.deep(q) {
                // Free at `next`, penetrating at `deep`: refine towards the contact.
                return self.settle(q, next, deep);
            }
            if next <= self.lower {
                return FingerState::Penetrating;
            }
            deep = next;
        }
    }

    /// Closes the free joint from `start` in steps until the next step would penetrate, then
    /// refines the contact; `FreeAtLimit` when it reaches `upper` free.
    fn close_until_contact(&mut self, q: &mut [f64], start: f64) -> FingerState {
        let mut free = start;
        self.set(q, free);
        while free < self.upper {
            let next = (free + self.step).min(self.upper);
            self.set(q, next);
            if self.deep(q) {
                return self.settle(q, free, next);
            }
            free = next;
        }
        FingerState::FreeAtLimit
    }
}

/// Adjusts every finger at object ← root `pose`, starting from `joints`.
pub fn adjust_fingers(
    hand: &impl ArticulatedHand,
    structure: &HandStructure,
    object: &ObjectModel,
    pose: &Isometry3<f64>,
    joints: &[f64],
    params: &AdjustmentParams,
) -> FingerOutcome {
    let at = HandAtObject {
        hand,
        structure,
        object,
        params,
    };
    let mut q = joints.to_vec();
    hand.apply_couplings(&mut q);
    let mut evaluations = 0usize;
    let mut states = Vec::with_capacity(structure.fingers.len());
    for (_, finger_joints) in &structure.fingers {
        let mut finger_states = Vec::with_capacity(finger_joints.len());
        for i in 0..finger_joints.len() {
            let joint = JointInFinger {
                finger_joints,
                index: i,
            };
            let Some(links) = finger_joints.get(i).and_then(|&j| structure.moves.get(j)) else {
                continue;
            };
            let Some(state) = adjust_joint(&at, pose, &mut q, joint, links, &mut evaluations)
            else {
                continue;
            };
            finger_states.push(state);
        }
        states.push(finger_states);
    }
    FingerOutcome {
        joints: q,
        states,
        evaluations,
    }
}

/// Joint `finger_joints[index]` of a finger whose actuated joints, proximal first, are
/// `finger_joints`.
#[derive(Debug, Clone, Copy)]
pub struct JointInFinger<'a> {
    pub finger_joints: &'a [usize],
    pub index: usize,
}

/// Adjusts one actuated joint in `q` as [`adjust_fingers`] does, with the penetration of the
/// links marked in `links` deciding where it stops: its whole subtree for a finger, one side
/// of a parallel jaw for [`super::parallel_jaw`]. `None` when the joint index or its limits
/// are out of range (a validated model has them).
pub fn adjust_joint<H: ArticulatedHand>(
    at: &HandAtObject<'_, H>,
    pose: &Isometry3<f64>,
    q: &mut [f64],
    joint: JointInFinger<'_>,
    links: &[bool],
    evaluations: &mut usize,
) -> Option<FingerState> {
    let HandAtObject {
        hand,
        structure,
        object,
        params,
    } = *at;
    let tol = super::free_threshold(params);
    let base_step = params.finger_step.abs().max(1e-4);
    let j = *joint.finger_joints.get(joint.index)?;
    let &[lo, hi] = structure.limits.get(j)?;
    let sign = structure.closing_sign.get(j).copied().unwrap_or(1.0);
    let step = base_step * structure.step_scale.get(j).copied().unwrap_or(1.0);
    let (lower, upper) = if sign < 0.0 { (-hi, -lo) } else { (lo, hi) };
    // Whether the last configuration found too deep was so because of the hand's own links
    // (the object was free there): that is what the joint ended against.
    let deep_by_hand = std::cell::Cell::new(false);
    let mut sweep = Sweep {
        hand,
        joint: j,
        sign,
        lower,
        upper,
        step,
        tol,
        pen: |q: &[f64]| {
            *evaluations += 1;
            let d = links_obstacle_depth(hand, structure, object, pose, q, links, tol);
            if d.max() > tol {
                deep_by_hand.set(d.object <= tol);
            }
            d.max()
        },
    };
    let start = q.get(j).map_or(lower, |v| sign * v);
    let state = if sweep.deep(q) {
        match sweep.open_until_free(q, start) {
            FingerState::Penetrating => {
                // `links` are this joint's whole subtree, so a distal link still in its
                // preshape angle can keep it penetrating however far it opens. Open the
                // distal joints of this finger too, then close this one again from its limit.
                let distal = joint.finger_joints.iter().skip(joint.index + 1);
                structure.open_joints(hand, q, distal);
                if sweep.deep(q) {
                    FingerState::Penetrating
                } else {
                    sweep.close_until_contact(q, lower)
                }
            }
            state => state,
        }
    } else {
        sweep.close_until_contact(q, start)
    };
    Some(match state {
        FingerState::Contact if deep_by_hand.get() => FingerState::Blocked,
        s => s,
    })
}
