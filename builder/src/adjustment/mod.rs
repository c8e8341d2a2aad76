//! The final hand configuration (paper §V-A): from a matched placement, the closest
//! penetration-free palm pose ([`palm`]), then each finger from proximal to distal opened out of
//! penetration or closed onto the object ([`fingers`]).
//!
//! The stages see the hand through [`ArticulatedHand`] (forward kinematics, couplings, limits)
//! and the object through [`crate::collision::ObjectModel`]. Penetration of a body is
//! [`crate::collision::body_penetration`]; "free" means depth ≤
//! [`free_threshold`] (half of `AdjustmentParams::penetration_tolerance`, 0.5 mm).

pub mod fingers;
pub mod palm;
pub mod parallel_jaw;

use crate::collision::{
    body_penetration, deepest_self_overlap, HandBody, ObjectModel, SelfCollisionPairs, SelfOverlap,
};
use graspdb_schema::hand::{HandModel, JointType};
use graspdb_schema::params::AdjustmentParams;
use nalgebra::Isometry3;

pub use fingers::{adjust_fingers, FingerOutcome, FingerState};
pub use palm::{adjust_palm, palm_neighbourhood, PalmOutcome, PalmSample, PalmStart};
pub use parallel_jaw::{centre_parallel_jaws, ParallelJaw};

/// Measured depth at or below which the adjustment calls a body free: half the tolerance.
/// Depth is measured at surface points ≤ `surface_spacing` apart, which can miss the deepest
/// point of a curved body by up to s²/(2r) (0.12 mm for s = 2 mm, a fingertip of r = 8 mm);
/// the other half of the tolerance absorbs that, so the true depth stays ≤ the tolerance.
pub fn free_threshold(params: &graspdb_schema::params::AdjustmentParams) -> f64 {
    0.5 * params.penetration_tolerance
}

/// What the adjustment needs of a hand: its model, its couplings and its forward kinematics.
pub trait ArticulatedHand {
    /// The validated model (joints, limits, fingers).
    fn model(&self) -> &HandModel;
    /// Applies mimic couplings and clamps every joint into its limits, in place.
    fn apply_couplings(&self, joints: &mut [f64]);
    /// Every superellipsoid posed in the hand-root frame (root ← body) for `joints`.
    fn root_bodies(&self, joints: &[f64]) -> Vec<HandBody>;
}

/// A hand about an object, with the adjustment's parameters: what a stage of the final
/// configuration moves and measures.
#[derive(Debug, Clone, Copy)]
pub struct HandAtObject<'a, H> {
    pub hand: &'a H,
    pub structure: &'a HandStructure,
    pub object: &'a ObjectModel,
    pub params: &'a AdjustmentParams,
}

/// Which links each joint moves, and the fingers' joints, resolved once per hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandStructure {
    /// `moves[j][l]`: link `l` moves when joint `j` (or a joint coupled to it) moves.
    pub moves: Vec<Vec<bool>>,
    /// Fingers: name and actuated joint indices, proximal first.
    pub fingers: Vec<(String, Vec<usize>)>,
    /// Links moved by no finger joint: the palm as far as the adjustment is concerned.
    pub palm_links: Vec<bool>,
    /// Joint limits [lower, upper] by joint index.
    pub limits: Vec<[f64; 2]>,
    /// By joint index: +1 when closing its finger increases the value, −1 when it decreases it.
    pub closing_sign: Vec<f64>,
    /// By joint index: the adjustment step per radian of `finger_step`, 1 for a revolute joint
    /// and [`PRISMATIC_STEP_PER_RADIAN`] m for a prismatic one.
    pub step_scale: Vec<f64>,
    /// Link pairs that must not overlap (the hand's own other links are obstacles).
    pub self_pairs: SelfCollisionPairs,
}

/// A prismatic joint's adjustment step per radian of a revolute one: the displacement of a
/// point 2 cm from a revolute axis (0.05 rad → 1 mm), a fingertip's lever on a small hand.
pub const PRISMATIC_STEP_PER_RADIAN: f64 = 0.02;

/// A hand model whose fingers or joints the adjustment cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StructureError {
    #[error("hand {hand}: {field}: {reason}")]
    Invalid {
        hand: String,
        field: String,
        reason: String,
    },
}

impl HandStructure {
    /// Resolves the link subtrees of every joint and the fingers' joint indices.
    pub fn new(model: &HandModel) -> Result<HandStructure, StructureError> {
        let err = |field: String, reason: String| StructureError::Invalid {
            hand: model.name.clone(),
            field,
            reason,
        };
        let link_index = |name: &str| model.links.iter().position(|l| l.name == name);
        let joint_index = |name: &str| model.joints.iter().position(|j| j.name == name);
        let nl = model.links.len();
        // Children of each link through joints.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); nl];
        let mut child_of_joint = Vec::with_capacity(model.joints.len());
        for (j, joint) in model.joints.iter().enumerate() {
            let p = link_index(&joint.parent).ok_or_else(|| {
                err(
                    format!("joints[{j}].parent"),
                    format!("unknown link {:?}", joint.parent),
                )
            })?;
            let c = link_index(&joint.child).ok_or_else(|| {
                err(
                    format!("joints[{j}].child"),
                    format!("unknown link {:?}", joint.child),
                )
            })?;
            children[p].push(c);
            child_of_joint.push(c);
        }
        let subtree = |root: usize| {
            let mut mark = vec![false; nl];
            let mut stack = vec![root];
            // A validated model is a tree; the mark stops a malformed cycle from looping.
            while let Some(l) = stack.pop() {
                if std::mem::replace(&mut mark[l], true) {
                    continue;
                }
                stack.extend(children[l].iter().copied());
            }
            mark
        };
        let mut moves: Vec<Vec<bool>> = child_of_joint.iter().map(|&c| subtree(c)).collect();
        // A joint also moves what its followers move.
        for (j, joint) in model.joints.iter().enumerate() {
            if let Some(m) = &joint.mimic {
                if let Some(leader) = joint_index(&m.joint) {
                    let follower = moves[j].clone();
                    for (l, f) in follower.into_iter().enumerate() {
                        moves[leader][l] |= f;
                    }
                }
            }
        }
        let mut fingers = Vec::new();
        let mut palm_links = vec![true; nl];
        let mut closing_sign = vec![1.0; model.joints.len()];
        for (f, finger) in model.fingers.iter().enumerate() {
            let mut idx = Vec::new();
            for (k, name) in finger.joints.iter().enumerate() {
                let j = joint_index(name).ok_or_else(|| {
                    err(
                        format!("fingers[{f}].joints[{k}]"),
                        format!("unknown joint {name:?}"),
                    )
                })?;
                for (l, m) in moves[j].iter().enumerate() {
                    if *m {
                        palm_links[l] = false;
                    }
                }
                if let Some(s) = closing_sign.get_mut(j) {
                    *s = finger.closes.sign();
                }
                idx.push(j);
            }
            fingers.push((finger.name.clone(), idx));
        }
        let limits = model.joints.iter().map(|j| j.limits).collect();
        let step_scale = model
            .joints
            .iter()
            .map(|j| match j.kind {
                JointType::Prismatic => PRISMATIC_STEP_PER_RADIAN,
                JointType::Revolute | JointType::Fixed => 1.0,
            })
            .collect();
        Ok(HandStructure {
            moves,
            fingers,
            palm_links,
            limits,
            closing_sign,
            step_scale,
            self_pairs: SelfCollisionPairs::new(model),
        })
    }

    /// The value at which joint `j` is fully open: its lower limit, or its upper one for a
    /// joint whose finger closes by decreasing it (a jaw whose 0 is closed). `None` for an
    /// unknown joint.
    pub fn open_value(&self, j: usize) -> Option<f64> {
        let &[lo, hi] = self.limits.get(j)?;
        let closes_down = self.closing_sign.get(j).is_some_and(|s| *s < 0.0);
        Some(if closes_down { hi } else { lo })
    }

    /// Sets each joint of `which` in `q` fully open ([`Self::open_value`]), then applies the
    /// hand's couplings.
    pub fn open_joints<'j>(
        &self,
        hand: &impl ArticulatedHand,
        q: &mut [f64],
        which: impl IntoIterator<Item = &'j usize>,
    ) {
        for &j in which {
            if let (Some(v), Some(open)) = (q.get_mut(j), self.open_value(j)) {
                *v = open;
            }
        }
        hand.apply_couplings(q);
    }

    /// `joints` with every finger joint fully open, couplings applied.
    pub fn opened(&self, hand: &impl ArticulatedHand, joints: &[f64]) -> Vec<f64> {
        let mut q = joints.to_vec();
        self.open_joints(hand, &mut q, self.fingers.iter().flat_map(|(_, js)| js));
        q
    }

    /// Links moved by any joint of finger `f`.
    pub fn finger_links(&self, f: usize) -> Vec<bool> {
        let nl = self.palm_links.len();
        let mut out = vec![false; nl];
        if let Some((_, joints)) = self.fingers.get(f) {
            for &j in joints {
                for (l, m) in self.moves[j].iter().enumerate() {
                    out[l] |= *m;
                }
            }
        }
        out
    }
}

/// Largest penetration depth of the bodies of the links marked in `links`, with the hand at
/// `joints` and object ← root `pose`. Stops early once above `stop_above`.
pub fn links_penetration(
    hand: &impl ArticulatedHand,
    object: &ObjectModel,
    pose: &Isometry3<f64>,
    joints: &[f64],
    links: &[bool],
    stop_above: f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    for b in hand.root_bodies(joints) {
        if !links.get(b.link as usize).copied().unwrap_or(false) {
            continue;
        }
        worst = worst.max(body_penetration(object, &b.moved(pose), stop_above));
        if worst > stop_above {
            break;
        }
    }
    worst
}

/// How deep the moving links are in each kind of obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObstacleDepth {
    /// Deepest penetration into the object (m).
    pub object: f64,
    /// Deepest overlap with another link of the hand that they must stay apart from (m); 0
    /// when the object depth already exceeded the early-stop bound (not measured).
    pub hand: f64,
}

impl ObstacleDepth {
    /// The larger of the two: what the adjustment compares with its tolerance.
    pub fn max(&self) -> f64 {
        self.object.max(self.hand)
    }
}

/// Depths by which the bodies of the links marked in `links` penetrate the object and the
/// other links of the hand that they must stay apart from (a finger closes until it touches
/// the object or another finger: design.md, final configuration), with the hand at `joints`
/// and object ← root `pose`. Stops early once a depth is above `stop_above`.
#[allow(clippy::too_many_arguments)]
pub fn links_obstacle_depth(
    hand: &impl ArticulatedHand,
    structure: &HandStructure,
    object: &ObjectModel,
    pose: &Isometry3<f64>,
    joints: &[f64],
    links: &[bool],
    stop_above: f64,
) -> ObstacleDepth {
    let bodies = hand.root_bodies(joints);
    let mut out = ObstacleDepth::default();
    for b in &bodies {
        if !links.get(b.link as usize).copied().unwrap_or(false) {
            continue;
        }
        out.object = out
            .object
            .max(body_penetration(object, &b.moved(pose), stop_above));
        if out.object > stop_above {
            return out;
        }
    }
    // Self-overlap does not depend on the palm pose: the root-frame bodies are compared.
    let own = deepest_self_overlap(&bodies, &structure.self_pairs, Some(links), stop_above);
    out.hand = own.map_or(0.0, |o| o.depth);
    out
}

/// The deepest overlap of the whole hand at `joints` between links that must stay apart.
pub fn hand_self_overlap(
    hand: &impl ArticulatedHand,
    structure: &HandStructure,
    joints: &[f64],
) -> Option<SelfOverlap> {
    deepest_self_overlap(
        &hand.root_bodies(joints),
        &structure.self_pairs,
        None,
        f64::INFINITY,
    )
}

/// The bodies of the links marked in `links`, posed in the hand-root frame for `joints`:
/// computed once and then moved by many palm poses with [`bodies_penetration`].
pub fn links_bodies(hand: &impl ArticulatedHand, joints: &[f64], links: &[bool]) -> Vec<HandBody> {
    hand.root_bodies(joints)
        .into_iter()
        .filter(|b| links.get(b.link as usize).copied().unwrap_or(false))
        .collect()
}

/// Largest penetration depth of root-frame `bodies` at object ← root `pose`; stops early
/// once above `stop_above`. `links_penetration` with the forward kinematics done beforehand.
pub fn bodies_penetration(
    object: &ObjectModel,
    bodies: &[HandBody],
    pose: &Isometry3<f64>,
    stop_above: f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    for b in bodies {
        worst = worst.max(body_penetration(object, &b.moved(pose), stop_above));
        if worst > stop_above {
            break;
        }
    }
    worst
}

impl ArticulatedHand for crate::hand::kinematics::HandKinematics {
    fn model(&self) -> &HandModel {
        crate::hand::kinematics::HandKinematics::model(self)
    }
    fn apply_couplings(&self, joints: &mut [f64]) {
        crate::hand::kinematics::HandKinematics::apply_couplings(self, joints)
    }
    fn root_bodies(&self, joints: &[f64]) -> Vec<HandBody> {
        self.bodies(joints)
            .into_iter()
            .map(|b| HandBody {
                link: b.link,
                pose: b.pose,
                shape: crate::collision::SuperellipsoidShape::from(&b.shape),
            })
            .collect()
    }
}
