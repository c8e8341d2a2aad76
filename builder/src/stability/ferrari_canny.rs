//! The Ferrari–Canny ε quality, L1 variant (paper §V-B; Ferrari and Canny 1992), and the L∞
//! variant ([`epsilon_linf`]).
//!
//! ε is the radius of the largest ball centred at the origin of wrench space that fits in the
//! convex hull of the union of all primitive contact wrenches ([`super::wrench`]): the
//! smallest wrench the grasp can resist in every direction when the sum of the contact
//! normal forces is at most 1. The contacts are force-closure iff ε > 0; the grasp counts as
//! stable only with ε above [`super::EPSILON_FLOOR`] ([`super::stable`]), which the hull's
//! round-off cannot reach.
//!
//! The hull is a real 6-D convex hull by qhull. `Qh` is not `Send`, so every call builds and
//! drops its own instance: calls from different rayon tasks never share one.

use super::wrench::{primitive_wrenches, FrictionModel, Wrench};
use super::StabilityError;
use crate::budget::{MemoryBudget, Site};
use nalgebra::{Matrix6, Point3, SymmetricEigen, Vector3, Vector6};

/// The result of a quality evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspQuality {
    /// Ferrari–Canny ε (L1), ≥ 0.
    pub epsilon: f64,
    /// ε > [`super::EPSILON_FLOOR`]: the origin is inside the hull by more than the hull's
    /// round-off can fake ([`super::is_stable`]).
    pub stable: bool,
}

impl GraspQuality {
    /// The quality of a grasp whose ε is `epsilon`: `stable` follows from it.
    pub fn from_epsilon(epsilon: f64) -> GraspQuality {
        GraspQuality {
            epsilon,
            stable: super::is_stable(epsilon),
        }
    }
}

/// Ratio of the smallest to the largest spread (eigenvalue of the wrench covariance) below
/// which the wrenches are taken to span fewer than 6 dimensions: the hull is flat, ε = 0.
const RANK_TOLERANCE: f64 = 1e-12;

/// Facets whose hyperplane passes closer than this to the origin leave it on the boundary
/// (well above qhull's joggle, see [`hull_builder`], so a boundary origin stays ε = 0).
const BOUNDARY_TOLERANCE: f64 = 1e-9;

/// ε of a set of primitive wrenches: min over hull facets of the distance from the origin to
/// the facet's hyperplane, 0 when the origin is not strictly inside or the hull is degenerate
/// (rank < 6, e.g. two antipodal contacts) — a degenerate hull is not an error.
///
/// Computed output-sensitively and exactly: the hull of a growing subset S of the wrenches
/// (seeded by the extreme points along ±each axis and ±each principal direction), whose
/// facets are checked against every wrench in order of their distance to the origin.
/// CH(S) ⊆ CH(W), so ε(S) ≤ ε(W); and when the nearest facet of CH(S) has no wrench of W
/// beyond its hyperplane (a support-function test, six multiply-adds per wrench), that
/// hyperplane supports CH(W) too, so ε(W) ≤ ε(S): ε(W) = ε(S). Otherwise the farthest wrench
/// beyond each facet nearer than the first valid one joins S and the hull is rebuilt. S ends
/// far smaller than W (a facet count that grows steeply with the points in 6-D), and a grasp
/// that is not force-closure stops as soon as a valid facet leaves the origin outside. The
/// result equals [`epsilon_l1_full_hull`] up to [`SUPPORT_TOLERANCE`]. Within the default
/// [`MemoryBudget`].
pub fn epsilon_l1(wrenches: &[Wrench]) -> Result<f64, StabilityError> {
    epsilon_l1_within(wrenches, &MemoryBudget::default())
}

/// [`epsilon_l1`] within `budget`: every hull is checked ([`hull_bytes`]) before qhull builds
/// it.
pub fn epsilon_l1_within(
    wrenches: &[Wrench],
    budget: &MemoryBudget,
) -> Result<f64, StabilityError> {
    if let Some(early) = trivial_epsilon(wrenches)? {
        return Ok(early);
    }
    let n = wrenches.len();
    let mut in_subset = vec![false; n];
    let mut subset: Vec<usize> = Vec::new();
    for i in seed_points(wrenches) {
        if !in_subset[i] {
            in_subset[i] = true;
            subset.push(i);
        }
    }
    loop {
        if subset.len() + 7 >= n {
            return whole_hull_epsilon(wrenches, budget);
        }
        let points: Vec<Wrench> = subset.iter().map(|&i| wrenches[i]).collect();
        if points.len() < 7 || affine_rank_deficient(&points) {
            return whole_hull_epsilon(wrenches, budget);
        }
        let Some(mut facets) = hull_facets(&points, budget)? else {
            return whole_hull_epsilon(wrenches, budget);
        };
        facets.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut added = false;
        for (d, normal) in &facets {
            // The wrench of W farthest beyond this facet's hyperplane.
            let mut far: Option<(usize, f64)> = None;
            for (i, w) in wrenches.iter().enumerate() {
                if in_subset[i] {
                    continue;
                }
                let excess = (0..6).map(|k| w[k] * normal[k]).sum::<f64>() - d;
                if excess > SUPPORT_TOLERANCE && far.is_none_or(|(_, e)| excess > e) {
                    far = Some((i, excess));
                }
            }
            match far {
                // A supporting hyperplane of CH(W): no nearer facet can matter any more.
                None => {
                    if added {
                        break;
                    }
                    return Ok(if *d <= BOUNDARY_TOLERANCE { 0.0 } else { *d });
                }
                Some((i, _)) => {
                    in_subset[i] = true;
                    subset.push(i);
                    added = true;
                }
            }
        }
        if !added {
            // Every facet was valid except none at all: an empty hull (qhull gave no facet).
            return whole_hull_epsilon(wrenches, budget);
        }
    }
}

/// A wrench of W counts as beyond a facet of the subset's hull only when it lies more than
/// this beyond its hyperplane: well above qhull's joggle (`QJ`, ~1e-11 relative) and the
/// round-off of a 6-term dot product, so coplanar cone edges are not re-added forever; the
/// ε it can miss is below it.
pub const SUPPORT_TOLERANCE: f64 = 1e-10;

/// ε by the whole hull of every wrench: qhull enumerates all facets and ε is the smallest
/// facet distance. The reference for [`epsilon_l1`] (same value, far slower for the 100–150
/// wrenches of a pipeline grasp). Within the default [`MemoryBudget`].
pub fn epsilon_l1_full_hull(wrenches: &[Wrench]) -> Result<f64, StabilityError> {
    match trivial_epsilon(wrenches)? {
        Some(early) => Ok(early),
        None => whole_hull_epsilon(wrenches, &MemoryBudget::default()),
    }
}

/// ε from the hull of all of `wrenches`, which [`trivial_epsilon`] has already let through
/// (the fallback of [`epsilon_l1_within`] comes here without checking them again).
fn whole_hull_epsilon(wrenches: &[Wrench], budget: &MemoryBudget) -> Result<f64, StabilityError> {
    let Some(facets) = hull_facets(wrenches, budget)? else {
        return Ok(0.0);
    };
    let eps = facets.iter().map(|f| f.0).fold(f64::INFINITY, f64::min);
    if !eps.is_finite() || eps <= BOUNDARY_TOLERANCE {
        return Ok(0.0);
    }
    Ok(eps)
}

/// ε without a hull when the answer is known: 0 for fewer than 7 wrenches or a flat set,
/// an error for non-finite input.
fn trivial_epsilon(wrenches: &[Wrench]) -> Result<Option<f64>, StabilityError> {
    // A 6-D hull with the origin strictly inside needs at least 7 points.
    if wrenches.len() < 7 {
        return Ok(Some(0.0));
    }
    if wrenches.iter().flatten().any(|v| !v.is_finite()) {
        return Err(StabilityError::Hull("a wrench is not finite".into()));
    }
    if affine_rank_deficient(wrenches) {
        return Ok(Some(0.0));
    }
    Ok(None)
}

/// The starting subset: the extreme wrench along ± each coordinate axis and ± each principal
/// direction of the wrenches' spread (at most 24 points, usually spanning 6-D).
fn seed_points(wrenches: &[Wrench]) -> Vec<usize> {
    let eig = spread(wrenches);
    let mut dirs: Vec<Vector6<f64>> = (0..6).map(|k| Vector6::ith(k, 1.0)).collect();
    dirs.extend(eig.eigenvectors.column_iter().map(|c| c.into_owned()));
    let mut out = Vec::with_capacity(2 * dirs.len());
    for u in dirs {
        for s in [1.0, -1.0] {
            let best = wrenches
                .iter()
                .enumerate()
                .map(|(i, w)| (i, s * Vector6::from_row_slice(w).dot(&u)))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, _)) = best {
                out.push(i);
            }
        }
    }
    out
}

/// A hull facet: (distance of the origin below its hyperplane, outward unit normal).
type Facet = (f64, [f64; 6]);

/// Bytes qhull keeps per facet of a 6-D hull, with our copy of its hyperplane: ~300 measured
/// (resident-set growth over the facet count of hulls of 1 362 to 1 313 816 facets, all
/// within 295–306 bytes, `QJ`), plus the 56-byte [`Facet`] we collect; 384 with margin.
pub const HULL_FACET_BYTES: f64 = 384.0;

/// Estimated facets of the joggled (`QJ`) 6-D hull of `n` primitive wrenches: 30·n^1.5, an
/// envelope of measured counts for friction-cone wrenches (4–64 contacts × 8 and 32 cone
/// edges, 32–2048 points: 1 362 to 1 313 816 facets, at most 0.82 of the estimate, the local
/// growth exponent 1.3–1.7; tested by `facet_estimate_bounds_qhull`). The upper bound
/// theorem (O(n³) facets in 6-D) is far above what cone wrenches give, and would refuse every
/// real grasp.
pub fn hull_facets_estimate(n: usize) -> f64 {
    30.0 * (n as f64).powf(1.5)
}

/// Bytes of the 6-D hull of `n` points: the coordinates twice (ours and qhull's copy) and
/// [`hull_facets_estimate`] facets of [`HULL_FACET_BYTES`].
pub fn hull_bytes(n: usize) -> f64 {
    2.0 * 48.0 * n as f64 + hull_facets_estimate(n) * HULL_FACET_BYTES
}

/// The 6-D hull of `points`, or `None` when qhull finds the input flat. Qhull reports flat or
/// near-flat input (QH6154, QH6271 ...) as precision errors: that is a hull of rank < 6, which
/// the rank test let through only at the margin. Anything else is a genuine failure. The hull
/// is refused before qhull starts when [`hull_bytes`] is over `budget`.
fn build_hull(
    points: &[Wrench],
    budget: &MemoryBudget,
) -> Result<Option<qhull::Qh<'static>>, StabilityError> {
    budget.check(Site::Hull, hull_bytes(points.len()), || {
        format!(
            "{} wrench points in 6-D, about {:.2e} facets",
            points.len(),
            hull_facets_estimate(points.len())
        )
    })?;
    let coords: Vec<f64> = points.iter().flatten().copied().collect();
    match hull_builder()?.build_managed(6, coords) {
        Ok(qh) => Ok(Some(qh)),
        Err(e) => {
            let msg = e.to_string();
            if is_degenerate_input(&msg) {
                Ok(None)
            } else {
                Err(StabilityError::Hull(msg))
            }
        }
    }
}

/// The facets of the hull of `points` as (distance of the origin below the hyperplane, outward
/// unit normal): the hyperplane is normal·x = distance, interior points have normal·x <
/// distance, so the distance is negative when the origin is outside. `None` when qhull finds
/// the input flat (rank < 6 at its precision) or gives no facet.
fn hull_facets(
    points: &[Wrench],
    budget: &MemoryBudget,
) -> Result<Option<Vec<Facet>>, StabilityError> {
    let Some(qh) = build_hull(points, budget)? else {
        return Ok(None);
    };
    let mut out = Vec::with_capacity(qh.num_facets());
    for facet in qh.facets() {
        if facet.upper_delaunay() {
            continue;
        }
        // Qhull's facet hyperplane: normal·x + offset = 0 with an outward unit normal, so
        // interior points have normal·x + offset < 0 and the origin's distance is −offset.
        let d = -facet.offset();
        let Some(&[a, b, c, e, f, g]) = facet.normal() else {
            return Err(StabilityError::Hull("facet without a 6-D normal".into()));
        };
        let normal = [a, b, c, e, f, g];
        if !d.is_finite() || normal.iter().any(|v| !v.is_finite()) {
            return Err(StabilityError::Hull(
                "facet hyperplane is not finite".into(),
            ));
        }
        out.push((d, normal));
    }
    if out.is_empty() {
        return Ok(None);
    }
    Ok(Some(out))
}

/// Qhull options: `QJ` joggles the input instead of merging facets. Every contact's cone
/// edges are coplanar in wrench space, and qhull's default for 5-D and up (`Qx`, exact
/// pre-merges) spends almost all its time merging those coplanar facets; a joggled hull is
/// simplicial and built without merges, at the cost of moving the points by a relative amount
/// of the order of 1e-11 (qhull widens it only if the hull fails), far below any ε that
/// matters. The joggle's random seed is qhull's fixed default, so results are deterministic.
fn hull_builder() -> Result<qhull::QhBuilder, StabilityError> {
    qhull::Qh::builder()
        .capture_stderr(true)
        .qhull_args(["QJ"])
        .map_err(|e| StabilityError::Hull(format!("qhull options: {e:?}")))
}

fn is_degenerate_input(msg: &str) -> bool {
    ["QH6154", "QH6271", "QH6214", "QH6213", "flat", "precision"]
        .iter()
        .any(|k| msg.contains(k))
}

/// The eigen-decomposition of the wrenches' scatter matrix (their spread about the mean): the
/// principal directions seed the subset hull, and a vanishing eigenvalue means a flat set.
fn spread(wrenches: &[Wrench]) -> SymmetricEigen<f64, nalgebra::U6> {
    let n = wrenches.len() as f64;
    let mean = wrenches
        .iter()
        .fold(Vector6::zeros(), |acc, w| acc + Vector6::from_row_slice(w))
        / n;
    let mut cov = Matrix6::zeros();
    for w in wrenches {
        let d = Vector6::from_row_slice(w) - mean;
        cov += d * d.transpose();
    }
    SymmetricEigen::new(cov)
}

/// True when the points' affine hull has dimension < 6.
fn affine_rank_deficient(wrenches: &[Wrench]) -> bool {
    let eig = spread(wrenches);
    let max = eig.eigenvalues.max();
    let min = eig.eigenvalues.min();
    max <= 0.0 || min <= RANK_TOLERANCE * max
}

/// Largest point set the L∞ construction keeps between two Minkowski steps (after reducing
/// to hull vertices) or forms in one step; beyond it [`epsilon_linf`] is an error rather than
/// an unbounded computation.
pub const LINF_MAX_POINTS: usize = 20_000;

/// Reduces `points` to the vertices of their convex hull; returns them unchanged when the
/// hull is flat (rank < 6) or too small to build.
fn hull_vertices(
    points: Vec<Wrench>,
    budget: &MemoryBudget,
) -> Result<Vec<Wrench>, StabilityError> {
    if points.len() < 7 || affine_rank_deficient(&points) {
        return Ok(points);
    }
    let Some(qh) = build_hull(&points, budget)? else {
        return Ok(points);
    };
    let mut out = Vec::with_capacity(qh.num_vertices());
    for v in qh.vertices() {
        if let Some(&[a, b, c, d, e, f]) = v.point() {
            out.push([a, b, c, d, e, f]);
        }
    }
    if out.len() < 7 {
        return Ok(points);
    }
    Ok(out)
}

/// Ferrari–Canny ε, L∞ variant: the radius of the largest origin-centred ball inside
/// CH(W₁ ⊕ W₂ ⊕ … ⊕ Wₙ), the convex hull of the Minkowski sum of the contacts' primitive
/// wrench sets Wᵢ (Ferrari and Canny 1992, eq. for Q∞): every contact pushes with a unit
/// normal force at once, rather than the forces summing to 1 (L1). It is built one contact at
/// a time, S ← vertices(CH(S ⊕ Wᵢ)), so only hull vertices are carried on; the final hull's ε
/// is computed as for L1. `per_contact[i]` is contact i's primitive wrenches.
///
/// The sum's hull can have O(nᵈ) vertices, so this is for a handful to a few dozen contacts:
/// a step that would form more than [`LINF_MAX_POINTS`] points is an error. Within the
/// default [`MemoryBudget`].
pub fn epsilon_linf(per_contact: &[Vec<Wrench>]) -> Result<f64, StabilityError> {
    epsilon_linf_within(per_contact, &MemoryBudget::default())
}

/// [`epsilon_linf`] within `budget` (every hull checked before it is built).
pub fn epsilon_linf_within(
    per_contact: &[Vec<Wrench>],
    budget: &MemoryBudget,
) -> Result<f64, StabilityError> {
    let mut sets = per_contact.iter().filter(|w| !w.is_empty());
    let Some(first) = sets.next() else {
        return Ok(0.0);
    };
    let mut acc: Vec<Wrench> = first.clone();
    for set in sets {
        let n = acc.len().saturating_mul(set.len());
        if n > LINF_MAX_POINTS {
            return Err(StabilityError::Hull(format!(
                "L∞ Minkowski sum of {} contacts grows to {n} points, more than the \
                 supported {LINF_MAX_POINTS}",
                per_contact.len()
            )));
        }
        let mut sum = Vec::with_capacity(n);
        for a in &acc {
            for b in set {
                sum.push(std::array::from_fn(|k| a[k] + b[k]));
            }
        }
        acc = hull_vertices(sum, budget)?;
    }
    epsilon_l1_within(&acc, budget)
}

/// Which Ferrari–Canny ε a [`grasp_quality_within`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QualityMetric {
    /// ε₁ ([`epsilon_l1`]): hull of the union of the primitive wrenches, normal forces summing
    /// to 1 (the paper's §V-B, and the pipeline's).
    #[default]
    L1,
    /// ε∞ ([`epsilon_linf`]): hull of the Minkowski sum of the contacts' wrench sets, every
    /// normal force at most 1; grows quickly with the number of contacts.
    Linf,
}

impl QualityMetric {
    /// The metric's name in the CLI and its JSON: `l1` or `linf`.
    pub fn name(self) -> &'static str {
        match self {
            QualityMetric::L1 => "l1",
            QualityMetric::Linf => "linf",
        }
    }
}

/// ε (L1) and the stability verdict of contacts `(point, outward normal)` under `model`,
/// within the default [`MemoryBudget`].
pub fn grasp_quality(
    contacts: &[(Point3<f64>, Vector3<f64>)],
    model: &FrictionModel,
) -> Result<GraspQuality, StabilityError> {
    grasp_quality_within(contacts, model, QualityMetric::L1, &MemoryBudget::default())
}

/// The `metric` ε and the stability verdict of contacts `(point, outward normal)` under
/// `model`, every hull within `budget`.
pub fn grasp_quality_within(
    contacts: &[(Point3<f64>, Vector3<f64>)],
    model: &FrictionModel,
    metric: QualityMetric,
    budget: &MemoryBudget,
) -> Result<GraspQuality, StabilityError> {
    let wrenches = primitive_wrenches(contacts, model)?;
    let epsilon = match metric {
        QualityMetric::L1 => epsilon_l1_within(&wrenches, budget)?,
        QualityMetric::Linf => {
            // primitive_wrenches gives the same number of wrenches per contact, in contact
            // order: the chunks are the contacts' wrench sets.
            let per = (wrenches.len() / contacts.len().max(1)).max(1);
            let sets: Vec<Vec<Wrench>> = wrenches.chunks(per).map(<[_]>::to_vec).collect();
            epsilon_linf_within(&sets, budget)?
        }
    };
    Ok(GraspQuality::from_epsilon(epsilon))
}

#[cfg(test)]
mod budget_tests {
    use super::*;

    fn random_contacts(n: usize, seed: u64) -> Vec<(Point3<f64>, Vector3<f64>)> {
        let mut rng = crate::rng::SplitMix64::new(seed);
        let mut r = || rng.next_f64() * 2.0 - 1.0;
        (0..n)
            .map(|_| {
                let d = Vector3::new(r(), r(), r()).normalize();
                (Point3::from(d * 0.05), d)
            })
            .collect()
    }

    fn model(edges: u32) -> FrictionModel {
        FrictionModel {
            mu: 0.5,
            edges,
            torque_scale: 0.05,
            centre: Point3::origin(),
        }
    }

    /// The facet estimate is above what qhull really makes for cone wrenches (small cases;
    /// the doc comment lists the measured large ones).
    #[test]
    fn facet_estimate_bounds_qhull() {
        for (contacts, edges) in [(4, 8), (8, 8), (16, 8), (4, 32)] {
            let w = primitive_wrenches(&random_contacts(contacts, 7), &model(edges)).unwrap();
            let qh = build_hull(&w, &MemoryBudget::default()).unwrap().unwrap();
            let est = hull_facets_estimate(w.len());
            assert!(
                (qh.num_facets() as f64) < est,
                "{contacts} × {edges}: {} facets, estimate {est}",
                qh.num_facets()
            );
        }
    }

    /// Over the budget, the hull is refused before qhull runs, naming the points and the fix;
    /// the same contacts fit the default budget.
    #[test]
    fn hull_over_budget_is_refused_naming_the_fix() {
        let c = random_contacts(16, 3);
        let tiny = MemoryBudget::from_mib(1);
        for e in [
            grasp_quality_within(&c, &model(8), QualityMetric::L1, &tiny).unwrap_err(),
            grasp_quality_within(&c[..3], &model(8), QualityMetric::Linf, &tiny).unwrap_err(),
        ] {
            let StabilityError::Budget(b) = &e else {
                panic!("{e}")
            };
            assert_eq!(b.site, Site::Hull);
            assert!(b.estimate > b.limit);
            let s = e.to_string();
            assert!(
                s.contains("wrench points") && s.contains("fewer contacts"),
                "{s}"
            );
        }
        assert!(grasp_quality(&c, &model(8)).is_ok());
        // quality's largest input (64 contacts × 32 edges) fits the default budget.
        assert!(hull_bytes(64 * 32) < crate::budget::DEFAULT_BYTES as f64);
    }
}
