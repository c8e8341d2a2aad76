//! Uniform scaling about the file's origin (design.md: object frame = file coordinates × the
//! recorded scale, no recentring; `--longest-side 0.30` is the paper's ~30 cm).

use super::SurfaceMesh;

/// The longest side of the axis-aligned bounding box (0 for an empty mesh).
pub fn longest_side(mesh: &SurfaceMesh) -> f64 {
    mesh.bounding_box()
        .map(|(lo, hi)| (hi - lo).max())
        .unwrap_or(0.0)
}

/// Scales `mesh` about the origin so its longest bounding-box side becomes `target`, and
/// returns the factor applied. A mesh with no extent, or a non-finite or non-positive
/// `target`, is left unchanged and the factor is 1.
pub fn scale_to_longest_side(mesh: &mut SurfaceMesh, target: f64) -> f64 {
    let side = longest_side(mesh);
    let factor = target / side;
    if !(side > 0.0 && target > 0.0 && factor.is_finite()) {
        return 1.0;
    }
    mesh.map_positions(|p| p * factor);
    factor
}
