//! The Ferrari–Canny ε quality, L1 variant (paper §V-B; Ferrari and Canny 1992).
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

/// Facets whose hyperplane passes closer than this to the origin leave it on the boundary.
const BOUNDARY_TOLERANCE: f64 = 1e-12;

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
    let qh = match qhull::Qh::builder()
        .capture_stderr(true)
        .build_managed(6, coords)
    {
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
