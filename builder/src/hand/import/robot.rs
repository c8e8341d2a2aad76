//! A robot description as read from URDF or MJCF, before it becomes a hand: links with their
//! collision geometry in the link frame, joints with their kind, origin, axis, limits and
//! couplings. Fixed joints are still present here; [`RobotDescription::fold_fixed`] merges
//! their child links into the parent.

use crate::hand::fitting::{CollisionPart, LinkGeometry};
use crate::hand::kinematics::joint_motion;
use graspdb_schema::hand::{JointType, Mimic};
use nalgebra::{Isometry3, Unit, Vector3};
use std::collections::BTreeMap;

/// One link and its collision geometry (link frame).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotLink {
    pub name: String,
    pub geometry: LinkGeometry,
}

/// One joint. The child frame is `origin · motion(q)` in the parent frame, the same
/// convention as the hand model.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotJoint {
    pub name: String,
    pub kind: JointType,
    pub parent: String,
    pub child: String,
    /// Parent ← joint frame at zero value.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// [lower, upper] (rad or m); [0, 0] for a fixed joint.
    pub limits: [f64; 2],
    pub mimic: Option<Mimic>,
}

/// A kinematic tree as a description gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    pub name: String,
    /// The base link: its frame is the hand frame.
    pub root: String,
    pub links: Vec<RobotLink>,
    /// Parents before children.
    pub joints: Vec<RobotJoint>,
    /// What the reader did that the user should know (couplings it could not express, ...).
    pub notes: Vec<String>,
}

impl RobotDescription {
    /// Root ← link for every link by name, for the joint values `q` by joint name (missing
    /// values are 0; mimic joints take `multiplier · leader + offset`). Limits are not applied.
    pub fn link_frames(&self, q: &BTreeMap<String, f64>) -> BTreeMap<String, Isometry3<f64>> {
        let value = |j: &RobotJoint| match &j.mimic {
            Some(m) => m.multiplier * q.get(&m.joint).copied().unwrap_or(0.0) + m.offset,
            None => q.get(&j.name).copied().unwrap_or(0.0),
        };
        let mut frames = BTreeMap::new();
        frames.insert(self.root.clone(), Isometry3::identity());
        for j in &self.joints {
            let Some(parent) = frames.get(&j.parent).copied() else {
                continue;
            };
            frames.insert(
                j.child.clone(),
                parent * j.origin * joint_motion(j.kind, &j.axis, value(j)),
            );
        }
        frames
    }

    /// Merges every link attached by a fixed joint into its parent: its geometry is moved into
    /// the parent frame and its child joints start from the parent. The root keeps its name
    /// and frame. Returns the names of the links folded away (each with the link it joined).
    pub fn fold_fixed(&mut self) -> Vec<(String, String)> {
        let mut folded = Vec::new();
        while let Some(ji) = self.joints.iter().position(|j| j.kind == JointType::Fixed) {
            let j = self.joints.remove(ji);
            let offset = j.origin;
            let child_parts = self
                .links
                .iter()
                .position(|l| l.name == j.child)
                .map(|i| self.links.remove(i).geometry.parts)
                .unwrap_or_default();
            if let Some(parent) = self.links.iter_mut().find(|l| l.name == j.parent) {
                parent
                    .geometry
                    .parts
                    .extend(child_parts.into_iter().map(|p| CollisionPart {
                        shape: p.shape,
                        pose: offset * p.pose,
                    }));
            }
            for other in &mut self.joints {
                if other.parent == j.child {
                    other.parent = j.parent.clone();
                    other.origin = offset * other.origin;
                }
            }
            folded.push((j.child, j.parent));
        }
        folded
    }
}
