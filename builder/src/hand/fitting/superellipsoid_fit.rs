//! Least-squares recovery of one superellipsoid from points on a surface (Solina and Bajcsy
//! 1990; Jaklič, Leonardis and Solina 2000, §2.3): minimise
//!
//! Σᵢ ( √(a1·a2·a3) · (F(xᵢ)^ε1 − 1) )²
//!
//! over the size (a1, a2, a3), shape (ε1, ε2) and pose (translation and rotation) with
//! Levenberg–Marquardt, starting from the principal axes and extents of the points. F is the
//! inside-outside function of [`crate::hand::superellipsoid`]; raising it to ε1 makes the
//! residual independent of the shape's exponents, and the √(a1a2a3) factor stops the fit from
//! shrinking the body to lower the cost.
//!
//! The Jacobian is taken by forward differences: eleven parameters and a few hundred points
//! make that cheap, and it avoids the awkward analytic derivative of |x|^(2/ε).

use graspdb_schema::hand::Superellipsoid;
use nalgebra::{
    Isometry3, Matrix3, Point3, SMatrix, SVector, SymmetricEigen, Translation3, UnitQuaternion,
    Vector3,
};

/// Number of parameters: ln a (3), ε (2), translation (3), rotation increment (3).
pub(super) const P: usize = 11;

/// Settings of one least-squares fit.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqOptions {
    /// Levenberg–Marquardt iterations at most.
    pub max_iterations: usize,
    /// Bounds on ε1 and ε2 during the fit (Solina and Bajcsy keep them in [0.1, 1.9] so that
    /// F stays smooth enough to fit).
    pub exponent_bounds: [f64; 2],
}

impl Default for LsqOptions {
    fn default() -> Self {
        LsqOptions {
            max_iterations: 100,
            exponent_bounds: [0.1, 1.9],
        }
    }
}

/// A fitted superellipsoid with the pose frame ← body and the final cost.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedSuperellipsoid {
    pub semi_axes: [f64; 3],
    pub exponents: [f64; 2],
    /// Frame of the points ← body.
    pub pose: Isometry3<f64>,
    /// Σ residual² at the end.
    pub cost: f64,
    pub iterations: usize,
}

impl FittedSuperellipsoid {
    /// As a schema body posed in the points' frame.
    pub fn to_schema(&self) -> Superellipsoid {
        Superellipsoid {
            semi_axes: self.semi_axes,
            exponents: self.exponents,
            pose: graspdb_schema::Pose::from_isometry(&self.pose),
        }
    }
}

/// A starting point: pose, semi-axes and exponents.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialGuess {
    pub pose: Isometry3<f64>,
    pub semi_axes: [f64; 3],
    pub exponents: [f64; 2],
}

/// Principal-axis initial guesses (Jaklič et al. §2.3.3): centre at the centroid, axes along
/// the eigenvectors of the points' covariance, semi-axes from the extent along each axis. One
/// guess per choice of the principal axis that becomes the body's z (the ε1 axis), each
/// right-handed, all with the exponents `exponents`.
pub fn principal_axis_guesses(points: &[Point3<f64>], exponents: [f64; 2]) -> Vec<InitialGuess> {
    if points.is_empty() {
        return Vec::new();
    }
    let n = points.len() as f64;
    let centroid = points
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.coords)
        / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p.coords - centroid;
        cov += d * d.transpose();
    }
    cov /= n;
    let eig = SymmetricEigen::new(cov);
    let axes: [Vector3<f64>; 3] = [0, 1, 2].map(|i| eig.eigenvectors.column(i).into_owned());
    let mut out = Vec::with_capacity(3);
    for z_axis in 0..3 {
        let x = axes[(z_axis + 1) % 3];
        let y = axes[(z_axis + 2) % 3];
        let z = x.cross(&y);
        let r = Matrix3::from_columns(&[x, y, z]);
        let rot = UnitQuaternion::from_matrix(&r);
        // Extent along each body axis, centred at the middle of the range.
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            let d = p.coords - centroid;
            for (k, axis) in [x, y, z].iter().enumerate() {
                let s = d.dot(axis);
                lo[k] = lo[k].min(s);
                hi[k] = hi[k].max(s);
            }
        }
        let mid = Vector3::new(
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        );
        let scale = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max).max(1e-9);
        let semi_axes = [0, 1, 2].map(|k| (0.5 * (hi[k] - lo[k])).max(1e-3 * scale));
        out.push(InitialGuess {
            pose: Isometry3::from_parts(Translation3::from(centroid + r * mid), rot),
            semi_axes,
            exponents,
        });
    }
    out
}

/// F(q)^ε1 for a body-frame point, evaluated on q scaled into the unit box so that it stays
/// finite (F is homogeneous of degree 2/ε1, so F^ε1 is of degree 2).
#[inline]
fn f_pow_e1(q: &Vector3<f64>, a: &[f64; 3], e: &[f64; 2]) -> f64 {
    let x = (q.x / a[0]).abs();
    let y = (q.y / a[1]).abs();
    let z = (q.z / a[2]).abs();
    let m = x.max(y).max(z);
    if m <= 0.0 {
        return 0.0;
    }
    let (x, y, z) = (x / m, y / m, z / m);
    let f = (x.powf(2.0 / e[1]) + y.powf(2.0 / e[1])).powf(e[1] / e[0]) + z.powf(2.0 / e[0]);
    m * m * f.powf(e[0])
}

/// One body as the fitters move it, in the [`P`] parameters' terms: ln of the semi-axes, the
/// exponents, the translation and the rotation (this fit and the joint refinement of a
/// link's bodies share it).
#[derive(Debug, Clone, Copy)]
pub(super) struct State {
    pub(super) ln_a: [f64; 3],
    pub(super) e: [f64; 2],
    pub(super) t: Vector3<f64>,
    pub(super) rot: UnitQuaternion<f64>,
}

impl State {
    /// The state moved by a parameter increment `d`: each new ln a through `bound_ln_a`, the
    /// exponents clamped into `e_bounds`; the rotation increment is a rotation vector applied
    /// in the body frame.
    pub(super) fn step(
        &self,
        d: &SVector<f64, P>,
        bound_ln_a: impl Fn(f64) -> f64,
        e_bounds: [f64; 2],
    ) -> State {
        State {
            ln_a: [0, 1, 2].map(|k| bound_ln_a(self.ln_a[k] + d[k])),
            e: [0, 1].map(|k| (self.e[k] + d[3 + k]).clamp(e_bounds[0], e_bounds[1])),
            t: self.t + Vector3::new(d[5], d[6], d[7]),
            rot: self.rot * UnitQuaternion::from_scaled_axis(Vector3::new(d[8], d[9], d[10])),
        }
    }

    fn residual(&self, p: &Point3<f64>) -> f64 {
        let a = self.ln_a.map(f64::exp);
        let q = self.rot.inverse_transform_vector(&(p.coords - self.t));
        (a[0] * a[1] * a[2]).sqrt() * (f_pow_e1(&q, &a, &self.e) - 1.0)
    }

    fn cost(&self, points: &[Point3<f64>]) -> f64 {
        points.iter().map(|p| self.residual(p).powi(2)).sum()
    }
}

/// Fits a superellipsoid to `points` from `guess` by Levenberg–Marquardt on the
/// inside-outside residual (Jaklič et al. eq. 2.39). Deterministic.
pub fn fit_superellipsoid(
    points: &[Point3<f64>],
    guess: &InitialGuess,
    opts: &LsqOptions,
) -> FittedSuperellipsoid {
    let scale = guess
        .semi_axes
        .iter()
        .fold(0.0f64, |m, &a| m.max(a))
        .max(1e-9);
    let ln_a_min = (1e-4 * scale).ln();
    let bounds = opts.exponent_bounds;
    let mut s = State {
        ln_a: guess.semi_axes.map(|a| a.max(1e-4 * scale).ln()),
        e: guess.exponents.map(|e| e.clamp(bounds[0], bounds[1])),
        t: guess.pose.translation.vector,
        rot: guess.pose.rotation,
    };
    // Difference steps: relative for sizes and exponents, in metres for the translation.
    let h: [f64; P] = [
        1e-6,
        1e-6,
        1e-6,
        1e-6,
        1e-6,
        1e-6 * scale,
        1e-6 * scale,
        1e-6 * scale,
        1e-6,
        1e-6,
        1e-6,
    ];
    let mut cost = s.cost(points);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    for _ in 0..opts.max_iterations {
        iterations += 1;
        let mut jtj = SMatrix::<f64, P, P>::zeros();
        let mut jtr = SVector::<f64, P>::zeros();
        let plus: Vec<State> = (0..P)
            .map(|k| {
                let mut d = SVector::<f64, P>::zeros();
                d[k] = h[k];
                s.step(
                    &d,
                    |v| v.max(f64::NEG_INFINITY),
                    [f64::NEG_INFINITY, f64::INFINITY],
                )
            })
            .collect();
        for p in points {
            let r = s.residual(p);
            let mut row = SVector::<f64, P>::zeros();
            for k in 0..P {
                row[k] = (plus[k].residual(p) - r) / h[k];
            }
            jtj += row * row.transpose();
            jtr += row * r;
        }
        if !jtj.iter().all(|v| v.is_finite()) || !jtr.iter().all(|v| v.is_finite()) {
            break;
        }
        let mut accepted = false;
        for _ in 0..12 {
            let mut a = jtj;
            for k in 0..P {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 4.0;
                continue;
            };
            let d = chol.solve(&(-jtr));
            let trial = s.step(&d, |v| v.max(ln_a_min), bounds);
            let trial_cost = trial.cost(points);
            if trial_cost.is_finite() && trial_cost < cost {
                let improvement = (cost - trial_cost) / cost.max(f64::MIN_POSITIVE);
                s = trial;
                cost = trial_cost;
                lambda = (lambda / 3.0).max(1e-12);
                accepted = true;
                if improvement < 1e-7 {
                    return finish(&s, cost, iterations);
                }
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    finish(&s, cost, iterations)
}

fn finish(s: &State, cost: f64, iterations: usize) -> FittedSuperellipsoid {
    FittedSuperellipsoid {
        semi_axes: s.ln_a.map(f64::exp),
        exponents: s.e,
        pose: Isometry3::from_parts(Translation3::from(s.t), s.rot),
        cost,
        iterations,
    }
}
