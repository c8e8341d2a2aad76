//! Hand placements: the object ← hand-root pose that superimposes the hand patch on an object
//! patch (paper §IV-B, after Goldman & Wipke's QSD superposition).
//!
//! Both descriptors carry a frame with rows λmin, λmax, n (eq. 3). The hand descriptor was
//! computed with negated normals, so its `frame[2]` is already the inward hand normal: aligning
//! it with the object's outward normal puts the palm against the surface. With F = [λmin λmax n]
//! (columns, patch → mesh) the pose is
//!
//!   R = F_o · Rz(φ) · F_hᵀ,   t = p_o − R·p_h,
//!
//! so the hand patch centre lands on the object patch centre, n_h on n_o, and λ_h on λ_o rolled
//! by φ about the normal. The roll φ is chosen by [`choose_roll`]:
//!
//! * Principal directions defined on both patches: φ ∈ {0, π}, i.e. λ as given or both λmin and
//!   λmax negated (a half-turn about n, which keeps the frame right-handed). Both are tried and
//!   the one whose circles agree better with one rotation shared by all circles is kept —
//!   because point 0 of every circle sits at polar angle 0 from λmin, the shared shift i = 0
//!   compares the circles as φ = 0 places them, and i = K/2 as φ = π does.
//! * Umbilic or planar patch on either side (λ meaningless): φ = 2π·i*/K where i* minimises
//!   the shared-shift cost Σ_m Σ_k (h_{m,k} − o_{m,(k+i) mod K})², refined between samples by a
//!   parabola through the three costs around the minimum. One shift shared by all circles,
//!   rather than a mean of the per-circle best shifts of eq. 5, because the per-circle shifts
//!   of a patch with a two-fold pattern (a cylinder) jump between i and i + K/2, and their
//!   circular mean is then meaningless.

use graspdb_schema::PatchDescriptor;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::{PI, TAU};

/// How a placement's roll about the normal was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RollSource {
    /// Principal directions aligned; `flipped` when λmin and λmax were both negated (φ = π).
    PrincipalDirections { flipped: bool },
    /// Umbilic or planar patch: roll from the circles' best shared cyclic shift.
    CircleShifts,
}

/// The roll φ about the object normal, and how it was chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roll {
    /// Radians, in [0, 2π).
    pub angle: f64,
    pub source: RollSource,
}

/// The frame of a patch as a rotation "mesh ← patch" (columns λmin, λmax, n), re-orthonormalised
/// by Gram–Schmidt from n and λmin so that it is a proper rotation even if the stored rows are
/// slightly off. `None` when the frame is degenerate or not finite.
pub fn patch_rotation(d: &PatchDescriptor) -> Option<Rotation3<f64>> {
    let n = Vector3::from(d.frame[2]);
    let l = Vector3::from(d.frame[0]);
    if !n.iter().chain(l.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let z = n.try_normalize(1e-12)?;
    let x = (l - z * l.dot(&z)).try_normalize(1e-9)?;
    let y = z.cross(&x);
    Some(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

/// Chooses the roll from the shared-shift costs (`costs[i]` for i in 0..K, as computed by
/// [`super::dissimilarity::HandCircles::shared_shift_costs`]); see the module doc.
/// `principal` is false when either patch is umbilic or planar. Ties prefer φ = 0.
pub fn choose_roll(costs: &[f64], principal: bool) -> Roll {
    let k = costs.len();
    if k == 0 {
        return Roll {
            angle: 0.0,
            source: RollSource::CircleShifts,
        };
    }
    if principal {
        // φ = π is shift K/2; for odd K it falls between two samples: average them.
        let half = if k.is_multiple_of(2) {
            costs[k / 2]
        } else {
            0.5 * (costs[k / 2] + costs[(k / 2 + 1) % k])
        };
        let flipped = half < costs[0];
        return Roll {
            angle: if flipped { PI } else { 0.0 },
            source: RollSource::PrincipalDirections { flipped },
        };
    }
    let mut best = 0usize;
    for (i, &c) in costs.iter().enumerate() {
        if c < costs[best] {
            best = i;
        }
    }
    let prev = costs[(best + k - 1) % k];
    let next = costs[(best + 1) % k];
    let curvature = prev - 2.0 * costs[best] + next;
    let offset = if k >= 3 && curvature > 0.0 && curvature.is_finite() {
        (0.5 * (prev - next) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let angle = (TAU * (best as f64 + offset) / k as f64).rem_euclid(TAU);
    Roll {
        angle,
        source: RollSource::CircleShifts,
    }
}

/// The object ← hand-root pose putting the hand patch on the object patch with roll `roll`
/// about the object normal (module doc). `None` when either frame or centre is degenerate.
pub fn place_hand(
    hand: &PatchDescriptor,
    object: &PatchDescriptor,
    roll: f64,
) -> Option<Isometry3<f64>> {
    let f_h = patch_rotation(hand)?;
    let f_o = patch_rotation(object)?;
    let p_h = Point3::from(hand.position);
    let p_o = Point3::from(object.position);
    if !(p_h.iter().chain(p_o.iter()).all(|v| v.is_finite()) && roll.is_finite()) {
        return None;
    }
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), roll);
    let r = f_o * rz * f_h.inverse();
    let q = UnitQuaternion::from_rotation_matrix(&r);
    let t = p_o.coords - q * p_h.coords;
    Some(Isometry3::from_parts(Translation3::from(t), q))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn descriptor(position: [f64; 3], frame: [[f64; 3]; 3]) -> PatchDescriptor {
        PatchDescriptor {
            vertex: 0,
            position,
            frame,
            kappa_min: 0.0,
            kappa_max: 10.0,
            shape_index: 0.5,
            curvedness: 7.0,
            symmetry_distance: 0.0,
            umbilic: false,
            circles: 1,
            points: 4,
            normal_variation: vec![1.0; 4],
            circle_complete: vec![true],
        }
    }

    #[test]
    fn maps_centre_normal_and_directions() {
        // Hand patch at (0, 0.05, 0.02), inward normal −z, λmin = x.
        let hand = descriptor(
            [0.0, 0.05, 0.02],
            [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
        );
        // Object patch at (0.1, 0, 0), outward normal +x, λmin = y.
        let object = descriptor(
            [0.1, 0.0, 0.0],
            [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
        );
        let pose = place_hand(&hand, &object, 0.0).unwrap();
        let centre = pose * Point3::from(hand.position);
        assert!((centre - Point3::from(object.position)).norm() < 1e-12);
        let n = pose.rotation * Vector3::from(hand.frame[2]);
        assert!((n - Vector3::x()).norm() < 1e-12);
        let l = pose.rotation * Vector3::from(hand.frame[0]);
        assert!((l - Vector3::y()).norm() < 1e-12);
        // Half-turn: λ negated, normal kept.
        let flipped = place_hand(&hand, &object, PI).unwrap();
        let l = flipped.rotation * Vector3::from(hand.frame[0]);
        assert!((l + Vector3::y()).norm() < 1e-12);
        let n = flipped.rotation * Vector3::from(hand.frame[2]);
        assert!((n - Vector3::x()).norm() < 1e-12);
        assert!((pose.rotation.quaternion().norm() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_frames_are_rejected() {
        let bad = descriptor([0.0; 3], [[0.0; 3], [0.0; 3], [0.0, 0.0, 1.0]]);
        assert!(patch_rotation(&bad).is_none());
        let nan = descriptor([0.0; 3], [[f64::NAN, 0.0, 0.0], [0.0; 3], [0.0, 0.0, 1.0]]);
        assert!(patch_rotation(&nan).is_none());
    }

    #[test]
    fn roll_choice() {
        // Principal: shift K/2 cheaper ⇒ flipped.
        let r = choose_roll(&[3.0, 2.0, 1.0, 2.0], true);
        assert_eq!(r.source, RollSource::PrincipalDirections { flipped: true });
        assert_eq!(r.angle, PI);
        // Tie ⇒ not flipped.
        let r = choose_roll(&[1.0, 2.0, 1.0, 2.0], true);
        assert_eq!(r.angle, 0.0);
        // Umbilic: a parabola with its minimum at 2.25 samples of 8.
        let costs: Vec<f64> = (0..8)
            .map(|i| {
                let d = i as f64 - 2.25;
                d * d
            })
            .collect();
        let r = choose_roll(&costs, false);
        assert!((r.angle - TAU * 2.25 / 8.0).abs() < 1e-12);
    }
}
