//! The hand model: a kinematic tree of links and revolute joints, each link a set of
//! superellipsoids, named preshapes and a contact-zone anchor (paper §III-A).
//!
//! Units are SI (metres, radians). Hand files are TOML; see `data/hands/sah.toml`.

use crate::pose::Pose;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A multi-body robot hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandModel {
    /// Short name, used in store keys and on the command line (`sah`).
    pub name: String,
    /// Free text: where the numbers come from.
    #[serde(default)]
    pub description: String,
    /// Name of the root link; the hand frame is this link's frame.
    pub root: String,
    pub links: Vec<Link>,
    /// Revolute joints. Their order is the hand's joint order everywhere (grasps, IPC replies).
    pub joints: Vec<Joint>,
    /// Fingers for the adjustment, each a list of its actuated joint names from proximal to
    /// distal (coupled joints follow their leader and are not listed).
    pub fingers: Vec<Finger>,
    pub preshapes: Vec<Preshape>,
    pub contact_zone: ContactZone,
}

/// A rigid link and the superellipsoids that model it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    pub name: String,
    #[serde(default)]
    pub bodies: Vec<Superellipsoid>,
}

/// A superellipsoid body: |x/a1|^(2/ε2) + |y/a2|^(2/ε2))^(ε2/ε1) + |z/a3|^(2/ε1) = 1
/// (Jaklič, Leonardis, Solina), posed in its link frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Superellipsoid {
    /// a1, a2, a3 (m), all > 0.
    pub semi_axes: [f64; 3],
    /// ε1 (north–south), ε2 (east–west), each in (0, 2].
    pub exponents: [f64; 2],
    /// Link ← body.
    #[serde(default)]
    pub pose: Pose,
}

/// A revolute joint between two links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    pub name: String,
    pub parent: String,
    pub child: String,
    /// Parent link ← joint frame at zero angle. The child link frame is the joint frame rotated
    /// by the joint angle about `axis`.
    pub origin: Pose,
    /// Rotation axis in the joint frame (normalised on validation).
    pub axis: [f64; 3],
    /// [lower, upper] (rad).
    pub limits: [f64; 2],
    /// When set, this joint's value is `multiplier · leader + offset` and is not free.
    // No `skip_serializing_if`: bincode (the store) is not self-describing, and a skipped field
    // makes the record undecodable.
    #[serde(default)]
    pub mimic: Option<Mimic>,
}

/// A coupling: `value = multiplier · joint + offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mimic {
    pub joint: String,
    #[serde(default = "one")]
    pub multiplier: f64,
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

/// A finger, for the proximal-to-distal adjustment of paper §V-A.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finger {
    pub name: String,
    /// Actuated flexion joints, proximal first. Closing = increasing the joint value.
    pub joints: Vec<String>,
}

/// A named hand configuration. Joints not named keep the value 0 clamped into their limits;
/// coupled joints are computed from their leaders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Preshape {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Joint name → value (rad).
    pub joints: BTreeMap<String, f64>,
}

/// The contact-zone anchor: the hand patch centre is the palmar hand-mesh vertex closest to
/// `point` (paper §III-A, "closest to the center of the middle finger's middle phalanx").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactZone {
    pub link: String,
    /// Point in the link frame (m).
    pub point: [f64; 3],
    /// Palmar direction in the link frame: the side of the hand that grasps.
    pub palmar: [f64; 3],
}

/// A hand file that cannot be used. Every variant names the field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandModelError {
    #[error("hand file is not valid TOML for a hand model: {0}")]
    Parse(String),
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
}
