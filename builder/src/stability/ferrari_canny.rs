//! The Ferrari–Canny ε quality, L1 variant (paper §V-B; Ferrari and Canny 1992), and the L∞
//! variant ([`epsilon_linf`]).
//!
//! ε is the radius of the largest ball centred at the origin of wrench space that fits in the
//! convex hull of the union of all primitive contact wrenches ([`super::wrench`]): the
//! smallest wrench the grasp can resist in every direction when the sum of the contact
//! normal forces is at most 1. A grasp is force-closure (stable) iff ε > 0.
//!
//! The hull is a real 6-D convex hull by qhull. `Qh` is not `Send`, so every call builds and
//! drops its own instance: calls from different rayon tasks never share one.

use super::wrench::{primitive_wrenches, FrictionModel, Wrench};
use super::StabilityError;
use nalgebra::{Matrix6, Point3, SymmetricEigen, Vector3, Vector6};

/// The result of a quality evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspQuality {
    /// Ferrari–Canny ε (L1), ≥ 0.
    pub epsilon: f64,
    /// ε > 0: the origin is strictly inside the hull, the grasp is force-closure.
    pub stable: bool,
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
pub fn epsilon_l1(wrenches: &[Wrench]) -> Result<f64, StabilityError> {
    // A 6-D hull with the origin strictly inside needs at least 7 points.
    if wrenches.len() < 7 {
        return Ok(0.0);
    }
    if wrenches.iter().flatten().any(|v| !v.is_finite()) {
        return Err(StabilityError::Hull("a wrench is not finite".into()));
    }
    if affine_rank_deficient(wrenches) {
        return Ok(0.0);
    }
    let coords: Vec<f64> = wrenches.iter().flatten().copied().collect();
    let qh = match hull_builder()?.build_managed(6, coords) {
        Ok(qh) => qh,
        Err(e) => {
            // Qhull reports flat or near-flat input (QH6154, QH6271 ...) as precision errors:
            // that is a hull of rank < 6, which the rank test above let through only at the
            // margin. Anything else is a genuine failure.
            let msg = e.to_string();
            if is_degenerate_input(&msg) {
                return Ok(0.0);
            }
            return Err(StabilityError::Hull(msg));
        }
    };
    let mut eps = f64::INFINITY;
    let mut facets = 0usize;
    for facet in qh.facets() {
        if facet.upper_delaunay() {
            continue;
        }
        facets += 1;
        // Qhull's facet hyperplane: normal·x + offset = 0 with an outward unit normal, so
        // interior points have normal·x + offset < 0 and the origin's distance is −offset.
        let d = -facet.offset();
        if !d.is_finite() {
            return Err(StabilityError::Hull("facet offset is not finite".into()));
        }
        if d <= BOUNDARY_TOLERANCE {
            return Ok(0.0);
        }
        eps = eps.min(d);
    }
    if facets == 0 || !eps.is_finite() {
        return Ok(0.0);
    }
    Ok(eps)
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

/// True when the points' affine hull has dimension < 6.
fn affine_rank_deficient(wrenches: &[Wrench]) -> bool {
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
    let eig = SymmetricEigen::new(cov);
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
fn hull_vertices(points: Vec<Wrench>) -> Result<Vec<Wrench>, StabilityError> {
    if points.len() < 7 || affine_rank_deficient(&points) {
        return Ok(points);
    }
    let coords: Vec<f64> = points.iter().flatten().copied().collect();
    let qh = match hull_builder()?.build_managed(6, coords) {
        Ok(qh) => qh,
        Err(e) => {
            let msg = e.to_string();
            if is_degenerate_input(&msg) {
                return Ok(points);
            }
            return Err(StabilityError::Hull(msg));
        }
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
/// a step that would form more than [`LINF_MAX_POINTS`] points is an error.
pub fn epsilon_linf(per_contact: &[Vec<Wrench>]) -> Result<f64, StabilityError> {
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
        acc = hull_vertices(sum)?;
    }
    epsilon_l1(&acc)
}

/// ε∞ and the stability verdict of contacts `(point, outward normal)` under `model`.
pub fn grasp_quality_linf(
    contacts: &[(Point3<f64>, Vector3<f64>)],
    model: &FrictionModel,
) -> Result<GraspQuality, StabilityError> {
    let wrenches = primitive_wrenches(contacts, model)?;
    let per = if contacts.is_empty() {
        1
    } else {
        wrenches.len() / contacts.len()
    };
    let sets: Vec<Vec<Wrench>> = wrenches.chunks(per.max(1)).map(<[_]>::to_vec).collect();
    let epsilon = epsilon_linf(&sets)?;
    Ok(GraspQuality {
        epsilon,
        stable: epsilon > 0.0,
    })
}

/// ε and the stability verdict of contacts `(point, outward normal)` under `model`.
pub fn grasp_quality(
    contacts: &[(Point3<f64>, Vector3<f64>)],
    model: &FrictionModel,
) -> Result<GraspQuality, StabilityError> {
    let wrenches = primitive_wrenches(contacts, model)?;
    let epsilon = epsilon_l1(&wrenches)?;
    Ok(GraspQuality {
        epsilon,
        stable: epsilon > 0.0,
    })
}
