//! Superellipsoids: the inside-outside function and the radial Euclidean distance of Jaklič,
//! Leonardis and Solina ("Segmentation and Recovery of Superquadrics", 2000, §2).
//!
//! In the body frame, F(x) = (|x/a1|^(2/ε2) + |y/a2|^(2/ε2))^(ε2/ε1) + |z/a3|^(2/ε1);
//! F < 1 inside, = 1 on the surface, > 1 outside. The radial Euclidean distance is the distance
//! from p to the surface point on the ray from the centre through p:
//! d = |p| · |1 − F(p)^(−ε1/2)|, here signed (negative inside). It is not the exact Euclidean
//! distance except for spheres, but it is never smaller than it, vanishes exactly on the
//! surface and has the right sign, which is all the iso-surface extraction needs.

use graspdb_schema::hand::Superellipsoid;
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// The inside-outside function F (< 1 inside, 1 on the surface, > 1 outside) at a point in
/// the body frame. Far points may give `+inf`, which is still "outside".
pub fn inside_outside(se: &Superellipsoid, p_body: &Point3<f64>) -> f64 {
    let [a1, a2, a3] = se.semi_axes;
    let [e1, e2] = se.exponents;
    let x = (p_body.x / a1).abs();
    let y = (p_body.y / a2).abs();
    let z = (p_body.z / a3).abs();
    (x.powf(2.0 / e2) + y.powf(2.0 / e2)).powf(e2 / e1) + z.powf(2.0 / e1)
}

/// The signed radial Euclidean distance (negative inside) at a point in the body frame.
///
/// F is homogeneous, F(t·p) = t^(2/ε1) F(p), so F is evaluated on p scaled to the unit box
/// (largest |pᵢ/aᵢ| = 1) to stay finite for every exponent; the surface radius along the ray
/// is then |p| / (M · F(q)^(ε1/2)) with M the scale. At the centre the limit −r along the
/// shortest semi-axis is returned.
pub fn radial_distance(se: &Superellipsoid, p_body: &Point3<f64>) -> f64 {
    let [a1, a2, a3] = se.semi_axes;
    let [e1, e2] = se.exponents;
    radial_distance_scaled(
        p_body.coords,
        [1.0 / a1, 1.0 / a2, 1.0 / a3],
        [2.0 / e2, e2 / e1, 2.0 / e1, e1 / 2.0],
        a1.min(a2).min(a3),
    )
}

/// `pw` = [2/ε2, ε2/ε1, 2/ε1, ε1/2].
#[inline]
fn radial_distance_scaled(p: Vector3<f64>, inv_a: [f64; 3], pw: [f64; 4], min_a: f64) -> f64 {
    let x = (p.x * inv_a[0]).abs();
    let y = (p.y * inv_a[1]).abs();
    let z = (p.z * inv_a[2]).abs();
    let m = x.max(y).max(z);
    if m <= 0.0 || !m.is_finite() {
        return if m <= 0.0 { -min_a } else { f64::INFINITY };
    }
    let (x, y, z) = (x / m, y / m, z / m);
    let f = (x.powf(pw[0]) + y.powf(pw[0])).powf(pw[1]) + z.powf(pw[2]);
    let norm = p.norm();
    norm * (1.0 - 1.0 / (m * f.powf(pw[3])))
}

/// A superellipsoid with its pose "root ← body" folded in, for fast repeated evaluation in the
/// root frame (the signed-distance grid, contact detection, Monte-Carlo tests).
#[derive(Debug, Clone)]
pub struct PosedSuperellipsoid {
    /// body ← root rotation.
    rot_inv: Matrix3<f64>,
    /// body ← root translation.
    t_inv: Vector3<f64>,
    inv_a: [f64; 3],
    pw: [f64; 4],
    min_a: f64,
    shape: Superellipsoid,
    pose: Isometry3<f64>,
}

impl PosedSuperellipsoid {
    /// `pose` is root ← body.
    pub fn new(shape: &Superellipsoid, pose: &Isometry3<f64>) -> Self {
        let inv = pose.inverse();
        let [a1, a2, a3] = shape.semi_axes;
        let [e1, e2] = shape.exponents;
        PosedSuperellipsoid {
            rot_inv: *inv.rotation.to_rotation_matrix().matrix(),
            t_inv: inv.translation.vector,
            inv_a: [1.0 / a1, 1.0 / a2, 1.0 / a3],
            pw: [2.0 / e2, e2 / e1, 2.0 / e1, e1 / 2.0],
            min_a: a1.min(a2).min(a3),
            shape: shape.clone(),
            pose: *pose,
        }
    }

    /// The point in the body frame.
    #[inline]
    pub fn to_body(&self, p_root: &Point3<f64>) -> Vector3<f64> {
        self.rot_inv * p_root.coords + self.t_inv
    }

    /// Signed radial distance (negative inside) of a root-frame point.
    #[inline]
    pub fn radial_distance(&self, p_root: &Point3<f64>) -> f64 {
        radial_distance_scaled(self.to_body(p_root), self.inv_a, self.pw, self.min_a)
    }

    /// The signed radial distance, or `None` when the point is outside the body-frame box
    /// [−a − band, a + band] (then its distance exceeds `band`, since the radial distance is
    /// never below the Euclidean one): a cheap cull before the `powf`s.
    #[inline]
    pub fn radial_distance_within(&self, p_root: &Point3<f64>, band: f64) -> Option<f64> {
        let q = self.to_body(p_root);
        let a = &self.shape.semi_axes;
        if q.x.abs() > a[0] + band || q.y.abs() > a[1] + band || q.z.abs() > a[2] + band {
            return None;
        }
        Some(radial_distance_scaled(q, self.inv_a, self.pw, self.min_a))
    }

    /// True when the root-frame point is strictly inside (F < 1).
    #[inline]
    pub fn contains(&self, p_root: &Point3<f64>) -> bool {
        inside_outside(&self.shape, &Point3::from(self.to_body(p_root))) < 1.0
    }

    /// Axis-aligned bounding box in the root frame: the body-frame box [−a, a] (which holds
    /// the whole superellipsoid for ε in (0, 2]) with its 8 corners transformed.
    pub fn aabb(&self) -> (Point3<f64>, Point3<f64>) {
        let a = self.shape.semi_axes;
        let mut lo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = Point3::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for c in 0..8u8 {
            let s = |bit: u8, v: f64| if c & bit != 0 { v } else { -v };
            let corner = self.pose * Point3::new(s(1, a[0]), s(2, a[1]), s(4, a[2]));
            lo = lo.inf(&corner);
            hi = hi.sup(&corner);
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use graspdb_schema::Pose;

    fn se(a: [f64; 3], e: [f64; 2]) -> Superellipsoid {
        Superellipsoid {
            semi_axes: a,
            exponents: e,
            pose: Pose::IDENTITY,
        }
    }

    #[test]
    fn sphere_distance_is_exact() {
        let s = se([0.02, 0.02, 0.02], [1.0, 1.0]);
        for p in [
            Point3::new(0.05, 0.0, 0.0),
            Point3::new(0.01, -0.02, 0.03),
            Point3::new(0.001, 0.002, -0.003),
        ] {
            let exact = p.coords.norm() - 0.02;
            assert!((radial_distance(&s, &p) - exact).abs() < 1e-12);
            let f = p.coords.norm_squared() / 0.0004;
            assert!((inside_outside(&s, &p) - f).abs() < 1e-9 * f.max(1.0));
        }
        assert!((radial_distance(&s, &Point3::origin()) + 0.02).abs() < 1e-15);
    }

    #[test]
    fn near_box_distances() {
        // ε → 0 tends to the box [−a, a]; along the axes the radial distance is exact.
        let b = se([0.01, 0.02, 0.03], [0.05, 0.05]);
        assert!((radial_distance(&b, &Point3::new(0.03, 0.0, 0.0)) - 0.02).abs() < 1e-12);
        assert!((radial_distance(&b, &Point3::new(0.0, -0.05, 0.0)) - 0.03).abs() < 1e-12);
        assert!((radial_distance(&b, &Point3::new(0.0, 0.0, 0.01)) + 0.02).abs() < 1e-12);
        // Towards a corner the surface point is within 4% of the box corner.
        let p = Point3::new(0.02, 0.04, 0.06);
        let to_corner = p.coords.norm() - Vector3::new(0.01, 0.02, 0.03).norm();
        let d = radial_distance(&b, &p);
        assert!(d >= to_corner && d < to_corner + 0.04 * Vector3::new(0.01, 0.02, 0.03).norm());
        // Just inside a face near the corner is inside the box.
        assert!(inside_outside(&b, &Point3::new(0.0095, 0.019, 0.0285)) < 1.0);
        assert!(inside_outside(&b, &Point3::new(0.0105, 0.0, 0.0)) > 1.0);
    }

    #[test]
    fn near_cylinder_distances() {
        // ε1 → 0, ε2 = 1: a cylinder of radius 0.02 and half-height 0.05 along z.
        let c = se([0.02, 0.02, 0.05], [0.02, 1.0]);
        for phi in [0.0f64, 0.7, 2.0, 4.0] {
            let p = Point3::new(0.035 * phi.cos(), 0.035 * phi.sin(), 0.0);
            assert!((radial_distance(&c, &p) - 0.015).abs() < 1e-12);
        }
        assert!((radial_distance(&c, &Point3::new(0.0, 0.0, 0.08)) - 0.03).abs() < 1e-12);
        assert!((radial_distance(&c, &Point3::new(0.0, 0.0, -0.01)) + 0.04).abs() < 1e-12);
        // Inside near the rim of the flat end, outside just beyond the radius.
        assert!(inside_outside(&c, &Point3::new(0.0135, 0.0135, 0.045)) < 1.0);
        assert!(inside_outside(&c, &Point3::new(0.0145, 0.0145, 0.0)) > 1.0);
    }

    #[test]
    fn posed_body_matches_body_frame() {
        let s = se([0.01, 0.02, 0.03], [0.5, 0.8]);
        let pose = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.3, -0.4, 0.5));
        let posed = PosedSuperellipsoid::new(&s, &pose);
        let pb = Point3::new(0.004, -0.01, 0.02);
        let pr = pose * pb;
        assert!((posed.radial_distance(&pr) - radial_distance(&s, &pb)).abs() < 1e-12);
        let (lo, hi) = posed.aabb();
        assert!(pr.x >= lo.x && pr.y >= lo.y && pr.z >= lo.z);
        assert!(pr.x <= hi.x && pr.y <= hi.y && pr.z <= hi.z);
    }
}
