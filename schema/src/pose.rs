//! Rigid poses as plain arrays, and their one conversion to and from `nalgebra`.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// A rigid transform "frame A ← frame B": it maps B coordinates into A.
///
/// `rotation` is a unit quaternion written `[x, y, z, w]` (the ROS order).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub translation: [f64; 3],
    pub rotation: [f64; 4],
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        translation: [0.0; 3],
        rotation: [0.0, 0.0, 0.0, 1.0],
    };

    /// Largest deviation of |q| from 1 that a pose may have: the one tolerance of every
    /// stored, hand-file, command-line and wire pose. Loose enough for quaternions typed with
    /// three decimals and for f32 round trips; the quaternion is normalised after the check.
    pub const QUATERNION_TOLERANCE: f64 = 1e-3;

    /// True when every component is finite and |q| is 1 within [`Self::QUATERNION_TOLERANCE`].
    pub fn is_valid(&self) -> bool {
        let finite = self
            .translation
            .iter()
            .chain(self.rotation.iter())
            .all(|v| v.is_finite());
        finite && (self.quaternion_norm() - 1.0).abs() <= Self::QUATERNION_TOLERANCE
    }

    /// |q| of the rotation.
    pub fn quaternion_norm(&self) -> f64 {
        self.rotation.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    /// The isometry of this pose, the quaternion normalised; `None` when the pose is not
    /// [valid](Self::is_valid).
    pub fn to_isometry(&self) -> Option<Isometry3<f64>> {
        if !self.is_valid() {
            return None;
        }
        let [x, y, z, w] = self.rotation;
        let [tx, ty, tz] = self.translation;
        Some(Isometry3::from_parts(
            Translation3::new(tx, ty, tz),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        ))
    }

    /// The pose of an isometry (`[x, y, z, w]` order).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Pose {
        let q = iso.rotation.quaternion();
        let t = iso.translation.vector;
        Pose {
            translation: [t.x, t.y, t.z],
            rotation: [q.i, q.j, q.k, q.w],
        }
    }
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}

impl From<&Isometry3<f64>> for Pose {
    fn from(iso: &Isometry3<f64>) -> Pose {
        Pose::from_isometry(iso)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn isometry_round_trip_keeps_translation_and_rotation() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let back = Pose::from_isometry(&iso).to_isometry().unwrap();
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
    }

    #[test]
    fn quaternion_order_is_x_y_z_w() {
        // 90° about z: [0, 0, sin 45°, cos 45°].
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let p = Pose {
            translation: [0.0; 3],
            rotation: [0.0, 0.0, h, h],
        };
        let v = p.to_isometry().unwrap() * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((v - nalgebra::Point3::new(0.0, 1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn one_tolerance_accepts_three_decimals_and_refuses_worse() {
        let typed = Pose {
            translation: [0.0; 3],
            rotation: [0.0, 0.0, 0.707, 0.707],
        };
        let iso = typed
            .to_isometry()
            .expect("three decimals are a unit quaternion");
        assert!(
            (iso.rotation.quaternion().norm() - 1.0).abs() < 1e-12,
            "normalised"
        );
        let off = Pose {
            translation: [0.0; 3],
            rotation: [0.0, 0.0, 0.0, 1.0 + 2.0 * Pose::QUATERNION_TOLERANCE],
        };
        assert!(off.to_isometry().is_none());
        let nan = Pose {
            translation: [f64::NAN, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        };
        assert!(nan.to_isometry().is_none());
    }
}
