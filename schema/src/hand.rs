//! The hand model: a kinematic tree of links and revolute, prismatic or fixed joints, each
//! link a set of superellipsoids, named preshapes and a contact-zone anchor (paper §III-A).
//!
//! Units are SI (metres, radians): a revolute joint's value is an angle in radians, a
//! prismatic joint's a displacement in metres, everywhere (preshapes, grasps, JSON, IPC).
//! Hand files are TOML; see `data/hands/sah.toml`. Every table refuses keys it does not know.

use crate::pose::Pose;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A multi-body robot hand.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandModel {
    /// Short name, used in store keys and on the command line (`sah`).
    pub name: String,
    /// Free text: where the numbers come from.
    #[serde(default)]
    pub description: String,
    /// Name of the root link; the hand frame is this link's frame.
    pub root: String,
    pub links: Vec<Link>,
    /// The joints. Their order is the hand's joint order everywhere (grasps, IPC replies).
    pub joints: Vec<Joint>,
    /// Fingers for the adjustment, each a list of its actuated joint names from proximal to
    /// distal (coupled joints follow their leader and are not listed).
    #[serde(default)]
    pub fingers: Vec<Finger>,
    pub preshapes: Vec<Preshape>,
    pub contact_zone: ContactZone,
    /// Self-collision rules: which link pairs that no joint joins may touch anyway.
    #[serde(default)]
    pub self_collision: SelfCollision,
}

/// Self-collision rules of a hand. The bodies of two links that no joint joins directly must
/// not overlap in any preshape or returned grasp, except for the pairs listed here (e.g. the
/// palm and a proximal phalanx across a two-axis knuckle whose middle link is massless).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SelfCollision {
    /// `[[self_collision.allow]] links = ["palm", "thumb_base"]`.
    #[serde(default)]
    pub allow: Vec<AllowedPair>,
}

/// Two links whose bodies are allowed to overlap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AllowedPair {
    pub links: [String; 2],
}

/// A rigid link and the superellipsoids that model it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    pub name: String,
    #[serde(default)]
    pub bodies: Vec<Superellipsoid>,
}

/// A superellipsoid body: |x/a1|^(2/ε2) + |y/a2|^(2/ε2))^(ε2/ε1) + |z/a3|^(2/ε1) = 1
/// (Jaklič, Leonardis, Solina), posed in its link frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Superellipsoid {
    /// a1, a2, a3 (m), all > 0.
    pub semi_axes: [f64; 3],
    /// ε1 (north–south), ε2 (east–west), each in (0, 2].
    pub exponents: [f64; 2],
    /// Link ← body.
    #[serde(default)]
    pub pose: Pose,
}

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointType {
    /// A rotation about `axis` by the joint value (rad). URDF's "continuous" reads as this.
    #[default]
    #[serde(alias = "continuous")]
    Revolute,
    /// A translation along `axis` by the joint value (m).
    Prismatic,
    /// No motion; the joint value is always 0 and its limits must be [0, 0].
    Fixed,
}

impl JointType {
    /// The unit of the joint value, for messages and docs.
    pub fn unit(self) -> &'static str {
        match self {
            JointType::Prismatic => "m",
            JointType::Revolute | JointType::Fixed => "rad",
        }
    }
}

/// A joint between two links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    pub name: String,
    /// `revolute` (the default; `continuous` is read as revolute), `prismatic` or `fixed`.
    #[serde(default, rename = "type")]
    pub kind: JointType,
    pub parent: String,
    pub child: String,
    /// Parent link ← joint frame at zero value. The child link frame is the joint frame
    /// rotated by the joint angle about `axis` (revolute) or moved by the joint displacement
    /// along `axis` (prismatic).
    pub origin: Pose,
    /// Rotation or translation axis in the joint frame (normalised on validation).
    pub axis: [f64; 3],
    /// [lower, upper]: rad for a revolute joint, m for a prismatic one.
    pub limits: [f64; 2],
    /// When set, this joint's value is `multiplier · leader + offset` and is not free.
    // No `skip_serializing_if`: bincode (the store) is not self-describing, and a skipped field
    // makes the record undecodable.
    #[serde(default)]
    pub mimic: Option<Mimic>,
}

/// A coupling: `value = multiplier · joint + offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
#[serde(deny_unknown_fields)]
pub struct Finger {
    pub name: String,
    /// Actuated flexion joints, proximal first (for a parallel jaw: its prismatic joint).
    pub joints: Vec<String>,
    /// Whether the finger closes by increasing its joint values (the default) or by
    /// decreasing them (a Franka jaw: 0 m is closed, 0.04 m open).
    #[serde(default)]
    pub closes: Closing,
}

/// The direction of a finger's joint values that closes it onto an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Closing {
    #[default]
    Increasing,
    Decreasing,
}

impl Closing {
    /// +1 when closing increases the joint value, −1 when it decreases it.
    pub fn sign(self) -> f64 {
        match self {
            Closing::Increasing => 1.0,
            Closing::Decreasing => -1.0,
        }
    }
}

/// A named hand configuration. Joints not named keep the value 0 clamped into their limits;
/// coupled joints are computed from their leaders.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preshape {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Joint name → value (rad, or m for a prismatic joint).
    pub joints: BTreeMap<String, f64>,
}

/// The contact-zone anchor: the hand patch centre is the palmar hand-mesh vertex closest to
/// `point` (paper §III-A, "closest to the center of the middle finger's middle phalanx").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// "ORIGIN: TOML parse error at line L, column C: MESSAGE", on one line
    /// ([`crate::toml_error::one_line`]); unknown keys and wrong types are reported so too.
    #[error("{0}")]
    Parse(String),
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
}

/// Slack on joint limits when checking preshape values (rad or m).
const LIMIT_TOL: f64 = 1e-9;

/// Most links (and joints) a hand may have. Real hands have tens (the SAH 21, a Shadow hand
/// about 30; the wire carries 32 link names); every stage after validation (self-collision
/// pairs, kinematics, the hand mesh) grows with them, so a file with thousands is refused here
/// rather than validated and then ground through.
pub const MAX_LINKS: usize = 256;

/// Most superellipsoid bodies a hand may have in all (the hand mesh evaluates each at every
/// grid point).
pub const MAX_BODIES: usize = 1024;

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> HandModelError {
    HandModelError::Invalid {
        field: field.into(),
        reason: reason.into(),
    }
}

fn check_finite(field: &str, values: &[f64]) -> Result<(), HandModelError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, format!("{values:?}: not a finite number")))
    }
}

fn check_pose(field: &str, pose: &Pose) -> Result<(), HandModelError> {
    check_finite(&format!("{field}.translation"), &pose.translation)?;
    check_finite(&format!("{field}.rotation"), &pose.rotation)?;
    if !pose.is_valid() {
        return Err(invalid(
            format!("{field}.rotation {:?}", pose.rotation),
            "not a unit quaternion [x, y, z, w]",
        ));
    }
    Ok(())
}

fn norm3(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn check_unique<'a>(
    list: &str,
    names: impl Iterator<Item = &'a str>,
) -> Result<(), HandModelError> {
    let mut seen = std::collections::BTreeSet::new();
    for (i, n) in names.enumerate() {
        if n.is_empty() {
            return Err(invalid(format!("{list}[{i}].name"), "empty name"));
        }
        if !seen.insert(n) {
            return Err(invalid(format!("{list}[{i}] \"{n}\""), "duplicate name"));
        }
    }
    Ok(())
}

impl HandModel {
    /// Parses and validates a hand file. `origin` (usually the file name) prefixes every error;
    /// on success joint axes and quaternions are normalised.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<HandModel, HandModelError> {
        let blank = text
            .lines()
            .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'));
        if blank {
            return Err(invalid(
                origin,
                "empty hand file (nothing but blanks and comments)",
            ));
        }
        let mut model: HandModel = toml::from_str(text).map_err(|e| {
            HandModelError::Parse(format!(
                "{origin}: {}",
                crate::toml_error::one_line(text, &e)
            ))
        })?;
        model.validate().map_err(|e| match e {
            HandModelError::Invalid { field, reason } => HandModelError::Invalid {
                field: format!("{origin}: {field}"),
                reason,
            },
            other => other,
        })?;
        model.normalise();
        Ok(model)
    }

    /// Scales joint axes and pose quaternions to unit length (call after [`Self::validate`]).
    pub fn normalise(&mut self) {
        fn unit_quat(p: &mut Pose) {
            let n = p.rotation.iter().map(|v| v * v).sum::<f64>().sqrt();
            if n > 0.0 {
                p.rotation.iter_mut().for_each(|v| *v /= n);
            }
        }
        for j in &mut self.joints {
            let n = norm3(&j.axis);
            if n > 0.0 {
                j.axis.iter_mut().for_each(|v| *v /= n);
            }
            unit_quat(&mut j.origin);
        }
        for l in &mut self.links {
            for b in &mut l.bodies {
                unit_quat(&mut b.pose);
            }
        }
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Checks the whole model; the first problem found is returned, naming its field.
    ///
    /// Checked: names present and unique; the links form one tree rooted at `root` (every
    /// other link is the child of exactly one joint, no cycles, all reachable); every number
    /// finite; semi-axes > 0; exponents in (0, 2]; unit quaternions; non-zero joint axes;
    /// lower ≤ upper limits; mimic leaders exist and are not themselves coupled; preshapes,
    /// fingers, allowed self-collision pairs and the contact zone name existing joints and
    /// links, with preshape values inside the limits. Whether preshapes self-penetrate needs
    /// geometry and is checked by the builder's `HandKinematics::new`.
    pub fn validate(&self) -> Result<(), HandModelError> {
        if self.name.trim().is_empty() {
            return Err(invalid("name", "empty hand name"));
        }
        if self.links.is_empty() {
            return Err(invalid("links", "the hand has no links"));
        }
        if self.links.len() > MAX_LINKS {
            return Err(invalid(
                "links",
                format!(
                    "{} links, more than the {MAX_LINKS} a hand may have (the later stages, \
                     self-collision pairs and the hand mesh, grow with them)",
                    self.links.len()
                ),
            ));
        }
        if self.joints.len() > MAX_LINKS {
            return Err(invalid(
                "joints",
                format!(
                    "{} joints, more than the {MAX_LINKS} a hand may have",
                    self.joints.len()
                ),
            ));
        }
        let bodies: usize = self.links.iter().map(|l| l.bodies.len()).sum();
        if bodies > MAX_BODIES {
            return Err(invalid(
                "links",
                format!("{bodies} bodies, more than the {MAX_BODIES} a hand may have"),
            ));
        }
        check_unique("links", self.links.iter().map(|l| l.name.as_str()))?;
        check_unique("joints", self.joints.iter().map(|j| j.name.as_str()))?;
        check_unique("preshapes", self.preshapes.iter().map(|p| p.name.as_str()))?;
        check_unique("fingers", self.fingers.iter().map(|f| f.name.as_str()))?;
        // Name → index maps (names are unique now): every lookup below is O(log n), so the
        // whole check is O(n log n) in links and joints.
        let links: std::collections::BTreeMap<&str, usize> = self
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let joints: std::collections::BTreeMap<&str, usize> = self
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.as_str(), i))
            .collect();
        let link_index = |name: &str| links.get(name).copied();
        let joint_index = |name: &str| joints.get(name).copied();
        let root = link_index(&self.root)
            .ok_or_else(|| invalid(format!("root \"{}\"", self.root), "no link has this name"))?;

        for (li, link) in self.links.iter().enumerate() {
            for (bi, b) in link.bodies.iter().enumerate() {
                let f = format!("links[{li}] \"{}\": bodies[{bi}]", link.name);
                check_finite(&format!("{f}.semi_axes"), &b.semi_axes)?;
                check_finite(&format!("{f}.exponents"), &b.exponents)?;
                if b.semi_axes.iter().any(|&a| a <= 0.0) {
                    return Err(invalid(
                        format!("{f}.semi_axes {:?}", b.semi_axes),
                        "every semi-axis must be > 0",
                    ));
                }
                if b.exponents.iter().any(|&e| e <= 0.0 || e > 2.0) {
                    return Err(invalid(
                        format!("{f}.exponents {:?}", b.exponents),
                        "exponents ε1, ε2 must be in (0, 2]",
                    ));
                }
                check_pose(&format!("{f}.pose"), &b.pose)?;
            }
        }

        // Tree structure: each non-root link has exactly one parent joint.
        let mut parent_joint: Vec<Option<usize>> = vec![None; self.links.len()];
        // parent_link[c] = the parent link of link c (through its parent joint).
        let mut parent_link: Vec<Option<usize>> = vec![None; self.links.len()];
        for (ji, j) in self.joints.iter().enumerate() {
            let f = format!("joints[{ji}] \"{}\"", j.name);
            // The fields the errors below name.
            let parent_field = format!("{f}: parent \"{}\"", j.parent);
            let child_field = format!("{f}: child \"{}\"", j.child);
            let p = link_index(&j.parent)
                .ok_or_else(|| invalid(&parent_field, "no link has this name"))?;
            let c = link_index(&j.child)
                .ok_or_else(|| invalid(&child_field, "no link has this name"))?;
            if p == c {
                return Err(invalid(
                    child_field,
                    "a joint cannot connect a link to itself",
                ));
            }
            if c == root {
                return Err(invalid(
                    child_field,
                    "the root link cannot be a joint's child",
                ));
            }
            if let Some(other) = parent_joint.get(c).copied().flatten() {
                let other_name = self
                    .joints
                    .get(other)
                    .map(|o| o.name.as_str())
                    .unwrap_or("");
                return Err(invalid(
                    child_field,
                    format!("link already has parent joint \"{other_name}\" (multiple parents)"),
                ));
            }
            if let Some(slot) = parent_joint.get_mut(c) {
                *slot = Some(ji);
            }
            if let Some(slot) = parent_link.get_mut(c) {
                *slot = Some(p);
            }
            check_pose(&format!("{f}.origin"), &j.origin)?;
            check_finite(&format!("{f}.axis"), &j.axis)?;
            if norm3(&j.axis) < 1e-9 {
                return Err(invalid(format!("{f}: axis {:?}", j.axis), "zero axis"));
            }
            check_finite(&format!("{f}: limits"), &j.limits)?;
            if j.limits[0] > j.limits[1] {
                return Err(invalid(
                    format!("{f}: limits {:?}", j.limits),
                    "lower > upper",
                ));
            }
            if j.kind == JointType::Fixed && (j.limits[0] != 0.0 || j.limits[1] != 0.0) {
                return Err(invalid(
                    format!("{f}: limits {:?}", j.limits),
                    "a fixed joint has limits [0, 0]",
                ));
            }
        }
        // Every link must reach the root through its parents. One pass, iterative (no
        // recursion, so a long chain cannot overflow the stack): `state` is 0 unknown, 1 on the
        // current walk, 2 known to reach the root. A walk stops at a known link, so every link
        // is walked once: O(n) in all.
        let mut state = vec![0u8; self.links.len()];
        if let Some(s) = state.get_mut(root) {
            *s = 2;
        }
        let mut path = Vec::new();
        for (li, link) in self.links.iter().enumerate() {
            let mut cur = li;
            path.clear();
            loop {
                match state.get(cur).copied() {
                    Some(2) => break,
                    Some(1) => {
                        return Err(invalid(
                            format!("links[{li}] \"{}\"", link.name),
                            "the joints form a cycle through this link",
                        ))
                    }
                    _ => {}
                }
                let Some(up) = parent_link.get(cur).copied().flatten() else {
                    return Err(invalid(
                        format!("links[{li}] \"{}\"", link.name),
                        format!("not reachable from the root link \"{}\"", self.root),
                    ));
                };
                if let Some(s) = state.get_mut(cur) {
                    *s = 1;
                }
                path.push(cur);
                cur = up;
            }
            for &p in &path {
                if let Some(s) = state.get_mut(p) {
                    *s = 2;
                }
            }
        }

        for (ji, j) in self.joints.iter().enumerate() {
            let Some(m) = &j.mimic else { continue };
            let f = format!("joints[{ji}] \"{}\": mimic", j.name);
            check_finite(&f, &[m.multiplier, m.offset])?;
            let leader_field = format!("{f}.joint \"{}\"", m.joint);
            let leader = joint_index(&m.joint)
                .ok_or_else(|| invalid(&leader_field, "no joint has this name"))?;
            if leader == ji {
                return Err(invalid(leader_field, "a joint cannot mimic itself"));
            }
            if self.joints.get(leader).is_some_and(|l| l.mimic.is_some()) {
                return Err(invalid(
                    leader_field,
                    "the leader is itself coupled (mimic chains are not allowed)",
                ));
            }
        }

        for (pi, p) in self.preshapes.iter().enumerate() {
            for (name, &v) in &p.joints {
                let f = format!("preshapes[{pi}] \"{}\": joints.{name}", p.name);
                let Some(j) = joint_index(name).and_then(|i| self.joints.get(i)) else {
                    return Err(invalid(f, "no joint has this name"));
                };
                check_finite(&f, &[v])?;
                if let Some(m) = &j.mimic {
                    return Err(invalid(
                        f,
                        format!("coupled to \"{}\"; set that joint instead", m.joint),
                    ));
                }
                if v < j.limits[0] - LIMIT_TOL || v > j.limits[1] + LIMIT_TOL {
                    return Err(invalid(
                        format!("{f} = {v} {}", j.kind.unit()),
                        format!("outside the limits {:?}", j.limits),
                    ));
                }
            }
        }

        for (fi, finger) in self.fingers.iter().enumerate() {
            let f = format!("fingers[{fi}] \"{}\"", finger.name);
            if finger.joints.is_empty() {
                return Err(invalid(
                    format!("{f}.joints"),
                    "a finger needs at least one joint",
                ));
            }
            for name in &finger.joints {
                if joint_index(name).is_none() {
                    return Err(invalid(
                        format!("{f}.joints \"{name}\""),
                        "no joint has this name",
                    ));
                }
            }
        }

        for (ai, pair) in self.self_collision.allow.iter().enumerate() {
            let f = format!("self_collision.allow[{ai}].links");
            for name in &pair.links {
                if link_index(name).is_none() {
                    return Err(invalid(format!("{f} \"{name}\""), "no link has this name"));
                }
            }
            if pair.links[0] == pair.links[1] {
                return Err(invalid(
                    format!("{f} {:?}", pair.links),
                    "a link always touches itself; name two different links",
                ));
            }
        }

        let cz = &self.contact_zone;
        if link_index(&cz.link).is_none() {
            return Err(invalid(
                format!("contact_zone.link \"{}\"", cz.link),
                "no link has this name",
            ));
        }
        check_finite("contact_zone.point", &cz.point)?;
        check_finite("contact_zone.palmar", &cz.palmar)?;
        if norm3(&cz.palmar) < 1e-9 {
            return Err(invalid(
                format!("contact_zone.palmar {:?}", cz.palmar),
                "zero direction",
            ));
        }
        Ok(())
    }
}
