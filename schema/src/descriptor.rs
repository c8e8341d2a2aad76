//! The local surface descriptor of one sampled point (paper §IV-A to §IV-C).

use serde::{Deserialize, Serialize};

/// What the store keeps of one surface patch: the geodesic circles reduced to their normal
/// variation, the QSD frame and curvatures, and the symmetry distance.
///
/// Circles are traversed counter-clockwise seen from outside (about `frame[2]`). Point 0 of every
/// circle is the first point at polar angle ≥ 0 measured from `frame[0]` (λmin) in the tangent
/// plane, so a cyclic shift of `i` points is a roll of about `2π·i/K` about the normal.
///
/// On the hand, every normal (the centre normal and the circle normals) is negated before the
/// descriptor is computed (paper §IV-B), so hand and object descriptors compare directly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatchDescriptor {
    /// Index of the centre vertex in the welded mesh.
    pub vertex: u32,
    /// Centre point p, in the mesh frame.
    pub position: [f64; 3],
    /// Rows λmin, λmax, n: a right-handed frame (eq. 3). For umbilic or planar patches λmin is an
    /// arbitrary but deterministic tangent direction and `umbilic` is set.
    pub frame: [[f64; 3]; 3],
    /// Principal curvatures of the fitted quadric, κmin ≤ κmax (1/m). Positive is convex with
    /// respect to the (outward) normal.
    pub kappa_min: f64,
    pub kappa_max: f64,
    /// Shape index Si = −(2/π)·atan((κmax+κmin)/(κmax−κmin)) with the sign convention of
    /// design.md: a convex cap seen with its outward normal gives +1 (eq. 2).
    pub shape_index: f64,
    /// Curvedness √((κmin² + κmax²)/2) (1/m).
    pub curvedness: f64,
    /// Symmetry distance Sd (eq. 4), in metres summed over all circle points.
    pub symmetry_distance: f64,
    /// The principal directions are undefined (κmax − κmin below the umbilic tolerance).
    pub umbilic: bool,
    /// M, the number of geodesic circles.
    pub circles: u16,
    /// K, the number of points per circle.
    pub points: u16,
    /// n_{m,k}·n for m in 0..M, k in 0..K, row-major by circle (eq. 5's inputs).
    pub normal_variation: Vec<f32>,
    /// Per circle: false when the iso-contour was not one closed loop (it hit a boundary, split,
    /// or ran past the truncation radius). Invalid circles are handled as ARCHITECTURE.md says.
    pub circle_complete: Vec<bool>,
}

impl PatchDescriptor {
    /// The normal variation of circle `m` (K values).
    pub fn circle(&self, m: usize) -> &[f32] {
        let k = self.points as usize;
        &self.normal_variation[m * k..(m + 1) * k]
    }

    /// True when all M circles are complete closed loops.
    pub fn is_complete(&self) -> bool {
        self.circle_complete.iter().all(|&c| c)
    }
}
