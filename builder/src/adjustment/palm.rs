//! Palm adjustment (paper §V-A): the penetration-free palm pose closest to the matched one.
//!
//! The 6-D neighbourhood of the placement is sampled deterministically (SplitMix64 from
//! `AdjustmentParams::seed`): `palm_samples` translations uniform in the ball of radius
//! `palm_translation` and rotation vectors uniform in the ball of radius `palm_rotation`,
//! rotations taken about the placement's contact point (the pivot), so a pure rotation keeps
//! the matched patch where it was. Candidates are tried in increasing distance
//! d = |Δt| + w·|Δθ| (w = `rotation_weight`, m/rad), the placement itself first, with pure
//! retreats along the contact normal added; the first
//! one that passes is the closest sampled penetration-free pose.
//!
//! A pose passes when the palm bodies are free and every finger is free either in the
//! preshape or opened to its limits (the fingers are adjusted afterwards).

use super::{bodies_penetration, links_bodies, ArticulatedHand, HandStructure};
use crate::collision::HandBody;
use crate::collision::ObjectModel;
use crate::rng::SplitMix64;
use graspdb_schema::params::AdjustmentParams;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// Bytes of the palm neighbourhood [`palm_neighbourhood`] makes for `params` (its random
/// samples, the unperturbed pose and the retreats), for the memory budget.
pub fn palm_neighbourhood_bytes(params: &AdjustmentParams) -> u64 {
    crate::budget::bytes(
        (params.palm_samples as usize).saturating_add(1 + RETREAT_STEPS),
        std::mem::size_of::<PalmSample>(),
    )
}

/// A sampled palm perturbation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PalmSample {
    pub translation: Vector3<f64>,
    /// Rotation vector (axis · angle, rad).
    pub rotation: Vector3<f64>,
    /// d = |Δt| + w·|Δθ|.
    pub distance: f64,
}

/// The outcome of the palm adjustment.
#[derive(Debug, Clone, PartialEq)]
pub struct PalmOutcome {
    /// Object ← hand root, penetration-free.
    pub pose: Isometry3<f64>,
    /// The perturbation applied (zero when the placement was already free).
    pub sample: PalmSample,
    /// Candidates tested (1 = the placement itself).
    pub tested: usize,
}

/// Uniform in the unit ball, by rejection from the cube.
fn in_unit_ball(rng: &mut SplitMix64) -> Vector3<f64> {
    loop {
        let v = Vector3::new(
            2.0 * rng.next_f64() - 1.0,
            2.0 * rng.next_f64() - 1.0,
            2.0 * rng.next_f64() - 1.0,
        );
        if v.norm_squared() <= 1.0 {
            return v;
        }
    }
}

/// Pure retreats along the contact normal added to the random samples (1/16 of the radius
/// apart): backing straight off the surface is the most common fix, and random samples in
/// 6-D are too sparse to land near that one direction.
const RETREAT_STEPS: usize = 16;

/// The deterministic neighbourhood, sorted by distance, the zero perturbation first: the
/// random samples plus [`RETREAT_STEPS`] translations along `retreat` (the object's outward
/// normal at the contact; ignored when zero).
pub fn palm_neighbourhood(params: &AdjustmentParams, retreat: &Vector3<f64>) -> Vec<PalmSample> {
    let mut rng = SplitMix64::new(params.seed);
    let zero = PalmSample {
        translation: Vector3::zeros(),
        rotation: Vector3::zeros(),
        distance: 0.0,
    };
    let mut out = vec![zero];
    let rt = params.palm_translation.max(0.0);
    let rr = params.palm_rotation.max(0.0);
    for _ in 0..params.palm_samples {
        let translation = in_unit_ball(&mut rng) * rt;
        let rotation = in_unit_ball(&mut rng) * rr;
        let distance = translation.norm() + params.rotation_weight * rotation.norm();
        out.push(PalmSample {
            translation,
            rotation,
            distance,
        });
    }
    if let Some(dir) = retreat.try_normalize(1e-12) {
        for k in 1..=RETREAT_STEPS {
            let translation = dir * (rt * k as f64 / RETREAT_STEPS as f64);
            out.push(PalmSample {
                translation,
                rotation: Vector3::zeros(),
                distance: translation.norm(),
            });
        }
    }
    out.sort_by(|a, b| a.distance.total_cmp(&b.distance));
    out
}

/// `pose` perturbed by `s`, rotating about `pivot` (object frame).
pub fn perturbed(pose: &Isometry3<f64>, pivot: &Point3<f64>, s: &PalmSample) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_scaled_axis(s.rotation);
    let about =
        Translation3::from(pivot.coords + s.translation) * rot * Translation3::from(-pivot.coords);
    about * pose
}

/// Where the palm adjustment starts.
#[derive(Debug, Clone, Copy)]
pub struct PalmStart<'a> {
    /// Object ← hand root of the placement.
    pub pose: Isometry3<f64>,
    /// The matched contact point (object frame): rotations are about it.
    pub pivot: Point3<f64>,
    /// The preshape's joint values, couplings applied.
    pub joints: &'a [f64],
}

/// The closest sampled penetration-free palm pose, or `None` when no sample passes.
pub fn adjust_palm(
    hand: &impl ArticulatedHand,
    structure: &HandStructure,
    object: &ObjectModel,
    start: &PalmStart<'_>,
    neighbourhood: &[PalmSample],
    params: &AdjustmentParams,
) -> Option<PalmOutcome> {
    let (pose, pivot, joints) = (&start.pose, &start.pivot, start.joints);
    let tol = super::free_threshold(params);
    // Each finger opened fully, the others as in the preshape.
    let opened: Vec<Vec<f64>> = structure
        .fingers
        .iter()
        .map(|(_, js)| {
            let mut q = joints.to_vec();
            structure.open_joints(hand, &mut q, js);
            q
        })
        .collect();
    // The palm never moves relative to the root and the finger joints are fixed during the
    // search, so every body is posed in the root frame once: per sample only the rigid palm
    // motion is applied (same bodies, same order, same early stop as `links_penetration`).
    let palm_bodies = links_bodies(hand, joints, &structure.palm_links);
    let finger_bodies: Vec<(Vec<HandBody>, Vec<HandBody>)> = (0..structure.fingers.len())
        .zip(&opened)
        .map(|(f, open)| {
            let links = structure.finger_links(f);
            (
                links_bodies(hand, joints, &links),
                links_bodies(hand, open, &links),
            )
        })
        .collect();
    for (tested, s) in neighbourhood.iter().enumerate() {
        let candidate = perturbed(pose, pivot, s);
        if bodies_penetration(object, &palm_bodies, &candidate, tol) > tol {
            continue;
        }
        let fingers_ok = finger_bodies.iter().all(|(preshape, open)| {
            bodies_penetration(object, preshape, &candidate, tol) <= tol
                || bodies_penetration(object, open, &candidate, tol) <= tol
        });
        if fingers_ok {
            return Some(PalmOutcome {
                pose: candidate,
                sample: *s,
                tested: tested + 1,
            });
        }
    }
    None
}
