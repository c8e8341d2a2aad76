//! Volume-driven fitting of a mesh part with several superellipsoids: initial bodies from a
//! k-means partition of the part's inside samples, and a joint refinement of all bodies that
//! maximises their agreement with the part's inside/outside samples.
//!
//! The least-squares fit of [`super::superellipsoid_fit`] matches one body to surface points;
//! for a link that is not convex (a hooked fingertip, a palm with a cut-out) a single body, or
//! equal slabs along the principal axis, leave large parts uncovered. Here the target is the
//! volume itself:
//!
//! - **Initialisation** ([`kmeans_bodies`]): k-means (Lloyd, seeded by farthest points from
//!   the lowest point along the principal axis) on the points of a uniform grid of samples
//!   that lie inside the part; each cluster is a convex cell of the part, and its body starts
//!   as the ellipsoid of the same second moments (a uniform solid ellipsoid of semi-axis a has
//!   variance a²/5 along it).
//! - **Joint refinement** ([`refine_bodies`]): Levenberg–Marquardt on the residuals
//!   rᵢ = maxᵦ σ(−dᵦ(pᵢ)/τ) − yᵢ over labelled samples (yᵢ = 1 inside the part, 0 outside),
//!   with dᵦ the signed radial distance to body b (Jaklič et al.), σ the logistic function,
//!   and τ annealed from 4 % to 1 % of the part's size so that bodies first feel distant
//!   uncovered volume and end with sharp boundaries. Σ rᵢ² tends to the number of
//!   misclassified samples, |A △ B|, as τ → 0, which is what the volume IoU penalises. Each
//!   residual depends on its maximal body only, so the normal equations are block diagonal:
//!   one 11 × 11 system per body (semi-axes as logarithms, ε1, ε2, translation, rotation
//!   vector), with forward-difference derivatives. A refinement is kept only when the hard
//!   IoU on the samples improves.

use super::split::PrincipalFrame;
use super::superellipsoid_fit::{State, P};
use crate::hand::superellipsoid::PosedSuperellipsoid;
use graspdb_schema::hand::Superellipsoid;
use graspdb_schema::Pose;
use nalgebra::{Isometry3, Matrix3, Point3, SMatrix, SVector, SymmetricEigen, Translation3};
use nalgebra::{UnitQuaternion, Vector3};

/// Lloyd iterations of the k-means.
const LLOYD_ITERATIONS: usize = 12;
/// Fewest inside samples a cluster needs to give a body.
const MIN_CLUSTER: usize = 8;
/// Softness τ at the start and at the end of the refinement, relative to the part's size.
const TAU_START: f64 = 0.04;
const TAU_END: f64 = 0.01;
/// A k-means cell of a link is mostly a box: its body starts as a rounded box (ε = 0.3) of
/// the cell's second moments (a uniform box of half-side a has variance a²/3 along it).
const CELL_EXPONENT: f64 = 0.3;
/// Exponent bounds during refinement (convex bodies, away from the singular 0 and 2).
const E_BOUNDS: [f64; 2] = [0.1, 1.9];
/// Beyond this many τ outside a body's box its occupancy (< e⁻¹²) counts as 0: the radial
/// distance is never below the Euclidean one, so the cull only skips negligible terms.
const CULL_TAUS: f64 = 12.0;

/// What the refinement needs of a body beyond the single fit's [`State`].
impl State {
    fn of(b: &Superellipsoid) -> Option<State> {
        let iso = b.pose.to_isometry()?;
        Some(State {
            ln_a: b.semi_axes.map(|a| a.max(f64::MIN_POSITIVE).ln()),
            e: b.exponents.map(|e| e.clamp(E_BOUNDS[0], E_BOUNDS[1])),
            t: iso.translation.vector,
            rot: iso.rotation,
        })
    }

    fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.t), self.rot)
    }

    fn schema(&self) -> Superellipsoid {
        Superellipsoid {
            semi_axes: self.ln_a.map(f64::exp),
            exponents: self.e,
            pose: Pose::from_isometry(&self.pose()),
        }
    }

    fn posed(&self) -> PosedSuperellipsoid {
        PosedSuperellipsoid::new(&self.schema(), &self.pose())
    }

    /// Moved by `d` (in the parameter order of [`P`]), sizes kept in [ln_lo, ln_hi].
    fn step_within(&self, d: &SVector<f64, P>, ln_lo: f64, ln_hi: f64) -> State {
        self.step(d, |v| v.clamp(ln_lo, ln_hi), E_BOUNDS)
    }
}

/// The occupancy of `p` in `body`, 0 when `p` is beyond [`CULL_TAUS`]·τ of its box.
#[inline]
fn body_occupancy(body: &PosedSuperellipsoid, p: &Point3<f64>, tau: f64) -> f64 {
    body.radial_distance_within(p, CULL_TAUS * tau)
        .map_or(0.0, |d| occupancy(d, tau))
}

/// σ(−d/τ): 1 deep inside, ½ on the surface, 0 far outside.
#[inline]
fn occupancy(d: f64, tau: f64) -> f64 {
    let x = d / tau;
    if x > 40.0 {
        0.0
    } else if x < -40.0 {
        1.0
    } else {
        1.0 / (1.0 + x.exp())
    }
}

/// Hard IoU of the union of `bodies` against labelled samples.
pub(crate) fn sample_iou(samples: &[(Point3<f64>, bool)], bodies: &[Superellipsoid]) -> f64 {
    let posed: Vec<PosedSuperellipsoid> = bodies
        .iter()
        // Fitted bodies always carry valid poses; one that did not would simply not count.
        .filter_map(|b| Some(PosedSuperellipsoid::new(b, &b.pose.to_isometry()?)))
        .collect();
    let (mut both, mut either) = (0usize, 0usize);
    for (p, inside) in samples {
        let f = posed.iter().any(|b| b.contains(p));
        both += usize::from(*inside && f);
        either += usize::from(*inside || f);
    }
    if either == 0 {
        0.0
    } else {
        both as f64 / either as f64
    }
}

/// `k` bodies from a k-means partition of `inside` (points inside the part), or `None` when
/// some cluster is too small to stand for a piece of the part.
pub(crate) fn kmeans_bodies(
    inside: &[Point3<f64>],
    k: usize,
    frame: &PrincipalFrame,
) -> Option<Vec<Superellipsoid>> {
    Some(
        kmeans_cells(inside, k, frame)?
            .into_iter()
            .map(|(b, _)| b)
            .collect(),
    )
}

/// The body of the largest of up to three k-means cells of `uncovered` (inside points the
/// current bodies miss): where one more body helps most. `None` when too few points are left.
pub(crate) fn body_for_uncovered(
    uncovered: &[Point3<f64>],
    frame: &PrincipalFrame,
) -> Option<Superellipsoid> {
    let k = (uncovered.len() / (4 * MIN_CLUSTER)).clamp(1, 3);
    (1..=k)
        .rev()
        .find_map(|k| kmeans_cells(uncovered, k, frame))?
        .into_iter()
        .max_by_key(|(_, n)| *n)
        .map(|(b, _)| b)
}

/// The k-means cells of `inside` as (moment ellipsoid, number of points).
fn kmeans_cells(
    inside: &[Point3<f64>],
    k: usize,
    frame: &PrincipalFrame,
) -> Option<Vec<(Superellipsoid, usize)>> {
    if k == 0 || inside.len() < k * MIN_CLUSTER {
        return None;
    }
    let size = (0..3)
        .map(|i| frame.hi[i] - frame.lo[i])
        .fold(0.0f64, f64::max)
        .max(1e-9);
    // Farthest-point seeds from the lowest point along the principal axis.
    let first = inside
        .iter()
        .enumerate()
        .min_by(|a, b| frame.coords(a.1).x.total_cmp(&frame.coords(b.1).x))
        .map(|(i, _)| i)?;
    let (centres, assign) = crate::kmeans::cluster(inside, first, k, LLOYD_ITERATIONS);
    if centres.len() < k {
        return None; // fewer than k distinct points
    }
    let mut bodies = Vec::with_capacity(k);
    for c in 0..k {
        let pts: Vec<&Point3<f64>> = inside
            .iter()
            .zip(&assign)
            .filter(|(_, a)| **a == c)
            .map(|(p, _)| p)
            .collect();
        if pts.len() < MIN_CLUSTER {
            return None;
        }
        let n = pts.len() as f64;
        let mean = pts.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
        let mut cov = Matrix3::zeros();
        for p in &pts {
            let d = p.coords - mean;
            cov += d * d.transpose();
        }
        let eig = SymmetricEigen::new(cov / n);
        let x: Vector3<f64> = eig.eigenvectors.column(0).into_owned();
        let y: Vector3<f64> = eig.eigenvectors.column(1).into_owned();
        let z = x.cross(&y);
        let r = Matrix3::from_columns(&[x, y, z]);
        let rot = UnitQuaternion::from_matrix(&r);
        // z = ±the third eigenvector, so the variances along x, y, z are the eigenvalues.
        let lam = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
        let semi_axes = lam.map(|l| (3.0 * l.max(0.0)).sqrt().max(1e-3 * size));
        bodies.push((
            Superellipsoid {
                semi_axes,
                exponents: [CELL_EXPONENT; 2],
                pose: Pose::from_isometry(&Isometry3::from_parts(Translation3::from(mean), rot)),
            },
            pts.len(),
        ));
    }
    Some(bodies)
}

/// Cost Σ rᵢ² and, per sample, the index of its maximal body and that body's occupancy.
fn evaluate(
    posed: &[PosedSuperellipsoid],
    samples: &[(Point3<f64>, bool)],
    tau: f64,
    owner: &mut [usize],
    occ: &mut [f64],
) -> f64 {
    let mut cost = 0.0;
    for (i, (p, inside)) in samples.iter().enumerate() {
        let (mut best, mut arg) = (0.0f64, 0usize);
        for (b, body) in posed.iter().enumerate() {
            let o = body_occupancy(body, p, tau);
            if o > best || b == 0 {
                best = o;
                arg = b;
            }
        }
        owner[i] = arg;
        occ[i] = best;
        let r = best - f64::from(u8::from(*inside));
        cost += r * r;
    }
    cost
}

/// Refines `bodies` jointly against labelled `samples` (see the module doc) for `iterations`
/// Levenberg–Marquardt steps. `size` is the part's extent (m). Returns the refined bodies
/// when their hard IoU on the samples is higher, else the bodies unchanged.
pub(crate) fn refine_bodies(
    bodies: &[Superellipsoid],
    samples: &[(Point3<f64>, bool)],
    size: f64,
    iterations: usize,
) -> Vec<Superellipsoid> {
    let Some(mut params) = bodies.iter().map(State::of).collect::<Option<Vec<_>>>() else {
        return bodies.to_vec();
    };
    if params.is_empty() || samples.is_empty() || !(size.is_finite() && size > 0.0) {
        return bodies.to_vec();
    }
    // No semi-axis beyond the part's own size: the samples cannot see much past it.
    let (ln_lo, ln_hi) = ((2e-3 * size).ln(), (0.6 * size).ln());
    let h: [f64; P] = [
        1e-4,
        1e-4,
        1e-4,
        1e-4,
        1e-4,
        1e-4 * size,
        1e-4 * size,
        1e-4 * size,
        1e-4,
        1e-4,
        1e-4,
    ];
    let n = samples.len();
    let mut owner = vec![0usize; n];
    let mut occ = vec![0.0f64; n];
    let mut trial_owner = vec![0usize; n];
    let mut trial_occ = vec![0.0f64; n];
    let mut lambda = 1e-2;
    let steps = iterations.max(1);
    for it in 0..steps {
        let tau = size
            * TAU_START
            * (TAU_END / TAU_START).powf(it as f64 / (steps.saturating_sub(1)).max(1) as f64);
        let posed: Vec<PosedSuperellipsoid> = params.iter().map(State::posed).collect();
        let cost = evaluate(&posed, samples, tau, &mut owner, &mut occ);
        // Per body: JᵀJ and Jᵀr over the samples it owns.
        let mut jtj = vec![SMatrix::<f64, P, P>::zeros(); params.len()];
        let mut jtr = vec![SVector::<f64, P>::zeros(); params.len()];
        for (b, pb) in params.iter().enumerate() {
            let plus: Vec<PosedSuperellipsoid> = (0..P)
                .map(|k| {
                    let mut d = SVector::<f64, P>::zeros();
                    d[k] = h[k];
                    pb.step_within(&d, f64::NEG_INFINITY, f64::INFINITY).posed()
                })
                .collect();
            for (i, (p, inside)) in samples.iter().enumerate() {
                // A sample no body reaches has no derivative to give.
                if owner[i] != b || occ[i] == 0.0 {
                    continue;
                }
                let r = occ[i] - f64::from(u8::from(*inside));
                let mut row = SVector::<f64, P>::zeros();
                for k in 0..P {
                    row[k] = (body_occupancy(&plus[k], p, tau) - occ[i]) / h[k];
                }
                if row.iter().all(|v| v.is_finite()) {
                    jtj[b] += row * row.transpose();
                    jtr[b] += row * r;
                }
            }
        }
        let mut accepted = false;
        for _ in 0..8 {
            let trial: Vec<State> = params
                .iter()
                .enumerate()
                .map(|(b, pb)| {
                    let mut a = jtj[b];
                    for k in 0..P {
                        a[(k, k)] += lambda * jtj[b][(k, k)].max(1e-9);
                    }
                    match a.cholesky() {
                        Some(ch) => pb.step_within(&ch.solve(&(-jtr[b])), ln_lo, ln_hi),
                        None => *pb,
                    }
                })
                .collect();
            let tposed: Vec<PosedSuperellipsoid> = trial.iter().map(State::posed).collect();
            let tcost = evaluate(&tposed, samples, tau, &mut trial_owner, &mut trial_occ);
            if tcost.is_finite() && tcost < cost {
                params = trial;
                lambda = (lambda / 3.0).max(1e-9);
                accepted = true;
                break;
            }
            lambda *= 4.0;
        }
        if !accepted && it + 1 < steps {
            // The softness changes next iteration, which changes the landscape: keep going.
            lambda = lambda.min(1e3);
        }
    }
    let refined: Vec<Superellipsoid> = params.iter().map(State::schema).collect();
    if sample_iou(samples, &refined) > sample_iou(samples, bodies) {
        refined
    } else {
        bodies.to_vec()
    }
}
