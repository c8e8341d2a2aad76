//! Rigid poses as plain arrays.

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

    /// True when every component is finite and the quaternion has unit norm within `tol`.
    pub fn is_valid(&self, tol: f64) -> bool {
        let finite = self
            .translation
            .iter()
            .chain(self.rotation.iter())
            .all(|v| v.is_finite());
        let n2: f64 = self.rotation.iter().map(|v| v * v).sum();
        finite && (n2.sqrt() - 1.0).abs() <= tol
    }
}

impl Default for Pose {
    fn default() -> Self {
        Pose::IDENTITY
    }
}
