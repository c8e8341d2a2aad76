//! The quadratic shape descriptor's surface fit (paper §IV-B, eq. 1): circle points in a local
//! frame (u, v, w) with w along the normal, a least-squares quadric w(u, v), its Hessian and the
//! principal curvatures and directions.

use nalgebra::{Matrix6, Vector2, Vector6};

/// κ·R below this (R the patch radius) counts as zero curvature: the patch is planar.
pub const PLANAR_TOLERANCE: f64 = 1e-4;
/// (κmax − κmin) below this fraction of |κmin| + |κmax| counts as umbilic.
pub const UMBILIC_TOLERANCE: f64 = 1e-3;

/// w(u, v) = a u² + b uv + c v² + d u + e v + f.
///
/// The linear and constant terms are fitted too: they absorb a normal that is slightly tilted
/// against the best-fit surface (vertex normals are area-weighted averages, not the surface
/// normal) and an offset of the centre, so that they do not leak into the curvature terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadric {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub e: f64,
    pub f: f64,
}

impl Quadric {
    /// Least-squares fit to points (u, v, w). Coordinates are divided by `scale` (the patch
    /// radius) to keep the normal equations well conditioned. `None` when the points do not
    /// determine a quadric (fewer than six in general position).
    pub fn fit(points: impl IntoIterator<Item = [f64; 3]>, scale: f64) -> Option<Quadric> {
        let s = if scale > 0.0 { scale } else { 1.0 };
        let mut ata = Matrix6::<f64>::zeros();
        let mut atw = Vector6::<f64>::zeros();
        let mut count = 0usize;
        for [u, v, w] in points {
            let (u, v, w) = (u / s, v / s, w / s);
            let row = Vector6::new(u * u, u * v, v * v, u, v, 1.0);
            ata += row * row.transpose();
            atw += row * w;
            count += 1;
        }
        if count < 6 {
            return None;
        }
        let x = ata.cholesky()?.solve(&atw);
        if x.iter().any(|c| !c.is_finite()) {
            return None;
        }
        // Undo the scaling: w/s = A (u/s)² + … ⇒ a = A/s, d = D, f = F·s.
        Some(Quadric {
            a: x[0] / s,
            b: x[1] / s,
            c: x[2] / s,
            d: x[3],
            e: x[4],
            f: x[5] * s,
        })
    }

    /// The Hessian [[2a, b], [b, 2c]] as (h11, h12, h22).
    pub fn hessian(&self) -> (f64, f64, f64) {
        (2.0 * self.a, self.b, 2.0 * self.c)
    }
}

/// Principal curvatures from a fitted quadric, with the positive-convex sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curvatures {
    /// κmin ≤ κmax (1/m), positive for a surface bending away from its normal (convex).
    pub kappa_min: f64,
    pub kappa_max: f64,
    /// Unit direction of κmin in the (u, v) tangent basis.
    pub dir_min: Vector2<f64>,
    /// κmax − κmin is below [`UMBILIC_TOLERANCE`] (directions undefined; `dir_min` = +u).
    pub umbilic: bool,
    /// Both curvatures are below [`PLANAR_TOLERANCE`] / R (then both are reported as 0).
    pub planar: bool,
}

impl Curvatures {
    /// Eigen-decomposition of −H. With w measured along the outward normal, a convex cap has
    /// w ≈ −ρ²/(2r), i.e. H = −I/r; the principal curvatures are the eigenvalues of −H so that
    /// the cap has κ = +1/r (the schema's sign). `radius` is the patch radius R, which sets the
    /// planar tolerance.
    pub fn from_quadric(q: &Quadric, radius: f64) -> Curvatures {
        let (h11, h12, h22) = q.hessian();
        let (p, r, s) = (-h11, -h12, -h22);
        let mean = 0.5 * (p + s);
        let half_diff = (0.25 * (p - s) * (p - s) + r * r).sqrt();
        let (kappa_min, kappa_max) = (mean - half_diff, mean + half_diff);
        // The κmax direction is at angle θ with tan 2θ = 2r / (p − s); κmin is perpendicular.
        let theta = 0.5 * (2.0 * r).atan2(p - s);
        let dir_min = Vector2::new(-theta.sin(), theta.cos());
        let scale = radius.abs().max(f64::MIN_POSITIVE);
        let planar = kappa_min.abs().max(kappa_max.abs()) * scale < PLANAR_TOLERANCE;
        let umbilic = planar
            || (kappa_max - kappa_min) <= UMBILIC_TOLERANCE * (kappa_min.abs() + kappa_max.abs());
        if planar {
            return Curvatures {
                kappa_min: 0.0,
                kappa_max: 0.0,
                dir_min: Vector2::x(),
                umbilic: true,
                planar: true,
            };
        }
        Curvatures {
            kappa_min,
            kappa_max,
            dir_min: if umbilic { Vector2::x() } else { dir_min },
            umbilic,
            planar,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(f: impl Fn(f64, f64) -> f64) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for i in 0..8 {
            for k in 0..20 {
                let rho = 0.004 * (i + 1) as f64;
                let t = std::f64::consts::TAU * k as f64 / 20.0;
                let (u, v) = (rho * t.cos(), rho * t.sin());
                out.push([u, v, f(u, v)]);
            }
        }
        out
    }

    #[test]
    fn exact_quadric_is_recovered() {
        let pts =
            samples(|u, v| 3.0 * u * u - 2.0 * u * v + 0.5 * v * v + 0.1 * u - 0.2 * v + 1e-3);
        let q = Quadric::fit(pts, 0.03).unwrap();
        assert!((q.a - 3.0).abs() < 1e-8, "{q:?}");
        assert!((q.b + 2.0).abs() < 1e-8);
        assert!((q.c - 0.5).abs() < 1e-8);
        assert!((q.d - 0.1).abs() < 1e-9);
        assert!((q.e + 0.2).abs() < 1e-9);
        assert!((q.f - 1e-3).abs() < 1e-11);
    }

    #[test]
    fn rotated_cylinder_gives_its_axis_as_the_minimum_direction() {
        // w = −(x')²/(2r) with x' along (cos 30°, sin 30°): κmax = 1/r across, κmin = 0 along.
        let r = 0.05;
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let pts = samples(|u, v| -((u * c + v * s).powi(2)) / (2.0 * r));
        let k = Curvatures::from_quadric(&Quadric::fit(pts, 0.03).unwrap(), 0.03);
        assert!((k.kappa_max - 1.0 / r).abs() < 1e-6, "{k:?}");
        assert!(k.kappa_min.abs() < 1e-6);
        // κmin runs along the axis, perpendicular to (c, s).
        assert!((k.dir_min.dot(&Vector2::new(c, s))).abs() < 1e-6, "{k:?}");
    }

    #[test]
    fn flat_points_are_planar() {
        let k = Curvatures::from_quadric(&Quadric::fit(samples(|_, _| 0.0), 0.03).unwrap(), 0.03);
        assert!(k.planar && k.umbilic);
        assert_eq!((k.kappa_min, k.kappa_max), (0.0, 0.0));
    }
}
