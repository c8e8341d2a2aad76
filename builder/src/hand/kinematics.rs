//! Forward kinematics of a hand model on `Isometry3<f64>`, with joint limits and mimic
//! couplings enforced.
//!
//! A joint's child link frame is `parent ← child = origin · Rot(axis, q)` for a revolute
//! joint (the joint frame at zero value, `origin` = parent ← joint, turned by q radians about
//! its axis), `origin · Trans(q · axis)` for a prismatic one (moved q metres along its axis),
//! and `origin` for a fixed one. Poses are "root ← link"; the root link's pose is the
//! identity.

use super::HandError;
use graspdb_schema::hand::{HandModel, JointType, Superellipsoid};
use graspdb_schema::{HandModelError, Pose};
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// The motion of a joint by `value` in its joint frame: a rotation of `value` rad about
/// `axis`, a translation of `value` m along it, or nothing.
pub fn joint_motion(kind: JointType, axis: &Unit<Vector3<f64>>, value: f64) -> Isometry3<f64> {
    match kind {
        JointType::Revolute => Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(axis, value),
        ),
        JointType::Prismatic => Translation3::from(axis.into_inner() * value).into(),
        JointType::Fixed => Isometry3::identity(),
    }
}

/// One superellipsoid of the hand posed in the root frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PosedBody {
    /// Index of its link in `HandModel::links`.
    pub link: u16,
    /// Index of the body within its link's `bodies`.
    pub body: usize,
    /// Root ← body.
    pub pose: Isometry3<f64>,
    pub shape: Superellipsoid,
}

#[derive(Debug, Clone)]
struct ResolvedJoint {
    kind: JointType,
    parent: usize,
    child: usize,
    origin: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
    limits: [f64; 2],
    /// (leader index, multiplier, offset).
    mimic: Option<(usize, f64, f64)>,
}

/// A validated hand model with link and joint indices resolved, ready for FK.
#[derive(Debug, Clone)]
pub struct HandKinematics {
    model: HandModel,
    root: usize,
    joints: Vec<ResolvedJoint>,
    /// Joint indices, parents before children.
    order: Vec<usize>,
    /// Per link: (body index, link ← body, shape).
    bodies: Vec<Vec<(Isometry3<f64>, Superellipsoid)>>,
}

impl HandKinematics {
    /// Validates the model (see [`HandModel::validate`]), resolves it, and refuses a preshape
    /// in which two links that must stay apart overlap by more than 0.5 mm, naming the pair
    /// ([`super::self_penetration::check_preshapes`]; design.md, hand model).
    pub fn new(model: &HandModel) -> Result<Self, HandModelError> {
        let kin = Self::resolve(model)?;
        super::self_penetration::check_preshapes(&kin)?;
        Ok(kin)
    }

    /// [`Self::new`] without the self-penetration check: for tools that measure or repair a
    /// self-penetrating preshape (the examples, the tests that show it is refused).
    pub fn resolve(model: &HandModel) -> Result<Self, HandModelError> {
        model.validate()?;
        let mut model = model.clone();
        model.normalise();
        let missing = |what: &str, name: &str| HandModelError::Invalid {
            field: format!("{what} \"{name}\""),
            reason: "no link or joint has this name".into(),
        };
        // `validate` has checked every pose; this only keeps a bad one an error, not a panic.
        let isometry = |field: String, pose: &Pose| {
            pose.to_isometry().ok_or(HandModelError::Invalid {
                field,
                reason: "not a finite pose with a unit quaternion [x, y, z, w]".into(),
            })
        };
        let root = model
            .link_index(&model.root)
            .ok_or_else(|| missing("root", &model.root))?;
        let mut joints = Vec::with_capacity(model.joints.len());
        for j in &model.joints {
            let parent = model
                .link_index(&j.parent)
                .ok_or_else(|| missing("parent", &j.parent))?;
            let child = model
                .link_index(&j.child)
                .ok_or_else(|| missing("child", &j.child))?;
            let mimic = match &j.mimic {
                Some(m) => Some((
                    model
                        .joint_index(&m.joint)
                        .ok_or_else(|| missing("mimic.joint", &m.joint))?,
                    m.multiplier,
                    m.offset,
                )),
                None => None,
            };
            let [x, y, z] = j.axis;
            joints.push(ResolvedJoint {
                kind: j.kind,
                parent,
                child,
                origin: isometry(format!("joints.{}.origin", j.name), &j.origin)?,
                axis: Unit::new_normalize(Vector3::new(x, y, z)),
                limits: j.limits,
                mimic,
            });
        }
        // Breadth-first from the root: validation guarantees a tree, so every joint is reached.
        let mut order = Vec::with_capacity(joints.len());
        let mut frontier = vec![root];
        while let Some(link) = frontier.pop() {
            for (ji, j) in joints.iter().enumerate() {
                if j.parent == link {
                    order.push(ji);
                    frontier.push(j.child);
                }
            }
        }
        let bodies = model
            .links
            .iter()
            .map(|l| {
                l.bodies
                    .iter()
                    .enumerate()
                    .map(|(i, b)| {
                        let field = format!("links.{}.bodies[{i}].pose", l.name);
                        Ok((isometry(field, &b.pose)?, b.clone()))
                    })
                    .collect::<Result<Vec<_>, HandModelError>>()
            })
            .collect::<Result<Vec<_>, HandModelError>>()?;
        Ok(HandKinematics {
            model,
            root,
            joints,
            order,
            bodies,
        })
    }

    /// The (validated, normalised) model.
    pub fn model(&self) -> &HandModel {
        &self.model
    }

    /// Number of joints (the length of every joint vector).
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// Index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.model.joint_index(name)
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.model.link_index(name)
    }

    /// The full joint vector of a named preshape: unnamed joints at 0 clamped into their
    /// limits, couplings applied.
    pub fn preshape(&self, name: &str) -> Result<Vec<f64>, HandError> {
        let p = self
            .model
            .preshapes
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| HandError::UnknownPreshape {
                hand: self.model.name.clone(),
                name: name.to_string(),
                available: self
                    .model
                    .preshapes
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        let mut q = vec![0.0; self.joints.len()];
        for (jname, &v) in &p.joints {
            if let Some(slot) = self.joint_index(jname).and_then(|i| q.get_mut(i)) {
                *slot = v;
            }
        }
        self.apply_couplings(&mut q);
        Ok(q)
    }

    /// Enforces the model on a joint vector: free joints are clamped into their limits
    /// (non-finite values become the value nearest 0), then every coupled joint is set to
    /// `multiplier · leader + offset`, clamped into its own limits. Extra values are ignored.
    pub fn apply_couplings(&self, joints: &mut [f64]) {
        for (j, q) in self.joints.iter().zip(joints.iter_mut()) {
            if j.mimic.is_none() {
                let v = if q.is_finite() { *q } else { 0.0 };
                *q = v.clamp(j.limits[0], j.limits[1]);
            }
        }
        for (i, j) in self.joints.iter().enumerate() {
            if let Some((leader, m, off)) = j.mimic {
                let lead = joints.get(leader).copied().unwrap_or(0.0);
                if let Some(q) = joints.get_mut(i) {
                    *q = (m * lead + off).clamp(j.limits[0], j.limits[1]);
                }
            }
        }
    }

    /// The joint vector `joints` with couplings applied; missing trailing values count as 0.
    pub fn coupled(&self, joints: &[f64]) -> Vec<f64> {
        let mut q: Vec<f64> = (0..self.joints.len())
            .map(|i| joints.get(i).copied().unwrap_or(0.0))
            .collect();
        self.apply_couplings(&mut q);
        q
    }

    /// Root ← link for every link (by link index), after [`Self::apply_couplings`].
    pub fn link_poses(&self, joints: &[f64]) -> Vec<Isometry3<f64>> {
        let q = self.coupled(joints);
        let mut poses = vec![Isometry3::identity(); self.model.links.len()];
        for &ji in &self.order {
            let Some(j) = self.joints.get(ji) else {
                continue;
            };
            let value = q.get(ji).copied().unwrap_or(0.0);
            let parent = poses
                .get(j.parent)
                .copied()
                .unwrap_or_else(Isometry3::identity);
            let local = j.origin * joint_motion(j.kind, &j.axis, value);
            if let Some(slot) = poses.get_mut(j.child) {
                *slot = parent * local;
            }
        }
        if let Some(r) = poses.get_mut(self.root) {
            *r = Isometry3::identity();
        }
        poses
    }

    /// Every superellipsoid of the hand posed in the root frame.
    pub fn bodies(&self, joints: &[f64]) -> Vec<PosedBody> {
        let poses = self.link_poses(joints);
        let mut out = Vec::new();
        for (li, (lp, bodies)) in poses.iter().zip(&self.bodies).enumerate() {
            for (bi, (bp, shape)) in bodies.iter().enumerate() {
                out.push(PosedBody {
                    link: u16::try_from(li).unwrap_or(u16::MAX),
                    body: bi,
                    pose: lp * bp,
                    shape: shape.clone(),
                });
            }
        }
        out
    }
}
