//! A superellipsoid hand body as a parry convex shape.
//!
//! F(x, y, z) = (|x/a₁|^(2/ε₂) + |y/a₂|^(2/ε₂))^(ε₂/ε₁) + |z/a₃|^(2/ε₁) (Jaklič, Leonardis,
//! Solina, "Segmentation and Recovery of Superquadrics", eq. 2.10); F < 1 inside. For
//! ε₁, ε₂ ∈ (0, 2] the body is convex, and it is the unit ball of the nested norm
//! N(u) = ‖(‖(u₁, u₂)‖_{p₂}, u₃)‖_{p₁}, u = (x/a₁, y/a₂, z/a₃), p = 2/ε. Its support function
//! is therefore the dual nested norm with the conjugate exponents q = p/(p − 1), evaluated
//! at (a₁d₁, a₂d₂, a₃d₃), and the support point is that norm's gradient: closed form, exact.

use super::convert::{vector_from_parry, vector_to_parry};
use graspdb_schema::hand::Superellipsoid;
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector;
use parry3d_f64::shape::SupportMap;

/// Exponents of the nested norm are kept ≥ this so the conjugate exponent stays finite
/// (ε = 2 exactly, the octahedron-like limit, has p = 1 and q = ∞).
const MIN_P: f64 = 1.0 + 1e-9;

/// A superellipsoid in its own body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuperellipsoidShape {
    /// a₁, a₂, a₃ (m).
    pub semi_axes: [f64; 3],
    /// ε₁ (north–south), ε₂ (east–west).
    pub exponents: [f64; 2],
}

impl From<&Superellipsoid> for SuperellipsoidShape {
    fn from(se: &Superellipsoid) -> Self {
        SuperellipsoidShape {
            semi_axes: se.semi_axes,
            exponents: se.exponents,
        }
    }
}

/// ‖(x, y)‖_q for x, y ≥ 0, computed without overflow for large q.
fn norm2_q(x: f64, y: f64, q: f64) -> f64 {
    let m = x.max(y);
    if m <= 0.0 {
        return 0.0;
    }
    if q.is_infinite() {
        return m;
    }
    m * ((x / m).powf(q) + (y / m).powf(q)).powf(1.0 / q)
}

/// (v / n)^(q − 1) for 0 ≤ v ≤ n, with 0/0 taken as 0.
fn ratio_pow(v: f64, n: f64, qm1: f64) -> f64 {
    if n <= 0.0 || v <= 0.0 {
        0.0
    } else {
        (v / n).min(1.0).powf(qm1)
    }
}

impl SuperellipsoidShape {
    /// The inside-outside function F (< 1 inside, 1 on the surface).
    pub fn inside_outside(&self, p: &Point3<f64>) -> f64 {
        let [a1, a2, a3] = self.semi_axes;
        let [e1, e2] = self.exponents;
        let xy = (p.x / a1).abs().powf(2.0 / e2) + (p.y / a2).abs().powf(2.0 / e2);
        xy.powf(e2 / e1) + (p.z / a3).abs().powf(2.0 / e1)
    }

    /// Signed radial Euclidean distance (Jaklič et al.): d = |p|·|1 − F^(−ε₁/2)|, negative
    /// inside. It is measured along the ray from the centre, so inside it bounds the true
    /// depth from above (conservative for penetration). At the centre itself it is −min aᵢ.
    pub fn radial_distance(&self, p: &Point3<f64>) -> f64 {
        let r = p.coords.norm();
        let f = self.inside_outside(p);
        if r <= 0.0 || f <= 0.0 {
            return -self.semi_axes.iter().copied().fold(f64::INFINITY, f64::min);
        }
        // F is homogeneous of degree 2/ε₁ along rays, so the surface point on the ray is
        // p·F^(−ε₁/2).
        let s = f.powf(-self.exponents[0] / 2.0);
        r * (1.0 - s)
    }

    /// The point of the body furthest along `dir` (body frame); the centre for a zero `dir`.
    pub fn support(&self, dir: &Vector3<f64>) -> Point3<f64> {
        let [a1, a2, a3] = self.semi_axes;
        let p1 = (2.0 / self.exponents[0]).max(MIN_P);
        let p2 = (2.0 / self.exponents[1]).max(MIN_P);
        let q1 = p1 / (p1 - 1.0);
        let q2 = p2 / (p2 - 1.0);
        let d = [(a1 * dir.x).abs(), (a2 * dir.y).abs(), (a3 * dir.z).abs()];
        let r = norm2_q(d[0], d[1], q2);
        let h = norm2_q(r, d[2], q1);
        if !(h > 0.0 && h.is_finite()) {
            return Point3::origin();
        }
        // Gradient of the dual norm h(D) = ‖(‖(D₁, D₂)‖_{q₂}, D₃)‖_{q₁}.
        let dh_dr = ratio_pow(r, h, q1 - 1.0);
        let u = [
            dh_dr * ratio_pow(d[0], r, q2 - 1.0),
            dh_dr * ratio_pow(d[1], r, q2 - 1.0),
            ratio_pow(d[2], h, q1 - 1.0),
        ];
        Point3::new(
            a1 * u[0] * dir.x.signum(),
            a2 * u[1] * dir.y.signum(),
            a3 * u[2] * dir.z.signum(),
        )
    }

    /// Radius of the smallest centred ball containing the body.
    pub fn bounding_radius(&self) -> f64 {
        // The superellipsoid lies inside its box [−a, a], whose half-diagonal bounds it.
        let [a1, a2, a3] = self.semi_axes;
        (a1 * a1 + a2 * a2 + a3 * a3).sqrt()
    }
}

impl SupportMap for SuperellipsoidShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let p = self.support(&vector_from_parry(dir));
        vector_to_parry(&p.coords)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn shape(a: [f64; 3], e: [f64; 2]) -> SuperellipsoidShape {
        SuperellipsoidShape {
            semi_axes: a,
            exponents: e,
        }
    }

    #[test]
    fn sphere_support_and_distance_are_exact() {
        let s = shape([0.02; 3], [1.0, 1.0]);
        let d = Vector3::new(1.0, 2.0, -2.0);
        let p = s.support(&d);
        assert!((p.coords - d.normalize() * 0.02).norm() < 1e-12);
        assert!((s.radial_distance(&Point3::new(0.05, 0.0, 0.0)) - 0.03).abs() < 1e-12);
        assert!((s.radial_distance(&Point3::new(0.0, -0.01, 0.0)) + 0.01).abs() < 1e-12);
    }

    #[test]
    fn ellipsoid_support_matches_the_closed_form() {
        // For an ellipsoid, support(d) = A²d / ‖A d‖.
        let s = shape([0.03, 0.01, 0.02], [1.0, 1.0]);
        let d = Vector3::new(0.3, -1.0, 0.7);
        let a = Vector3::new(0.03, 0.01, 0.02);
        let expect = a.component_mul(&a).component_mul(&d) / a.component_mul(&d).norm();
        assert!((s.support(&d).coords - expect).norm() < 1e-12);
    }

    #[test]
    fn box_like_support_is_a_corner() {
        let s = shape([0.03, 0.01, 0.02], [0.1, 0.1]);
        let p = s.support(&Vector3::new(1.0, -1.0, 1.0));
        assert!(
            (p.coords - Vector3::new(0.03, -0.01, 0.02)).norm() < 2e-3,
            "{p}"
        );
    }

    proptest! {
        /// The support point lies on the surface (F = 1) and no surface point goes further
        /// along the direction: the defining property of a support function.
        #[test]
        fn support_is_on_surface_and_maximal(
            a in proptest::array::uniform3(0.005f64..0.05),
            e1 in 0.2f64..2.0, e2 in 0.2f64..2.0,
            d in proptest::array::uniform3(-1.0f64..1.0),
            probes in proptest::collection::vec((0.0f64..std::f64::consts::TAU, -std::f64::consts::PI..std::f64::consts::PI), 32),
        ) {
            let s = shape(a, [e1, e2]);
            let d = Vector3::from(d);
            prop_assume!(d.norm() > 1e-3);
            let p = s.support(&d);
            let f = s.inside_outside(&p);
            prop_assert!((f - 1.0).abs() < 1e-6, "F = {f}");
            let h = p.coords.dot(&d);
            for (eta_w, omega) in probes {
                // Parametric surface point (Jaklič eq. 2.9).
                let eta = eta_w.sin() * std::f64::consts::FRAC_PI_2;
                let sp = |x: f64, e: f64| x.signum() * x.abs().powf(e);
                let q = Vector3::new(
                    a[0] * sp(eta.cos(), e1) * sp(omega.cos(), e2),
                    a[1] * sp(eta.cos(), e1) * sp(omega.sin(), e2),
                    a[2] * sp(eta.sin(), e1),
                );
                prop_assert!(q.dot(&d) <= h + 1e-9, "{} > {}", q.dot(&d), h);
            }
        }
    }
}
