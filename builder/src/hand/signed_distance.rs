//! The hand's signed distance sampled on a regular grid (paper §III-A, steps 1–2): value =
//! min over bodies of the signed radial Euclidean distance ([`super::superellipsoid`]).
//!
//! The grid covers the union of the bodies' bounding boxes plus [`MARGIN_CELLS`] cells, so
//! every boundary sample is outside the hand. Each body is only evaluated on samples within
//! [`BAND_CELLS`] cells of its bounding box; elsewhere the value is capped at that band.
//! This truncation is exact where it matters: the radial distance is never smaller than the
//! Euclidean distance, so a body left out at a sample is farther than the band there, and
//! every sample within one (diagonal) cell of the surface sees all bodies that are nearer.
//! Slabs of constant z are computed in parallel with rayon.

use super::superellipsoid::PosedSuperellipsoid;
use super::{HandError, PosedBody};
use crate::budget::{MemoryBudget, Site};
use nalgebra::Point3;
use rayon::prelude::*;

/// The paper's grid spacing (Fig. 2: 2.2 mm).
pub const DEFAULT_SPACING: f64 = 0.0022;
/// Empty cells around the hand's bounding box.
pub const MARGIN_CELLS: usize = 2;
/// Bodies are evaluated within this many cells of their bounding box; values beyond it are
/// capped at `BAND_CELLS · spacing`.
pub const BAND_CELLS: f64 = 3.0;
/// Largest grid accepted (points), about 0.5 GB of `f64`.
pub const MAX_GRID_POINTS: usize = 64_000_000;

/// Samples of a scalar field on a regular grid; sample (i, j, k) is at
/// `origin + spacing · (i, j, k)` and stored at `i + nx · (j + ny · k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceGrid {
    pub origin: Point3<f64>,
    pub spacing: f64,
    /// [nx, ny, nz].
    pub dims: [usize; 3],
    pub values: Vec<f64>,
}

impl DistanceGrid {
    /// Linear index of sample (i, j, k).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Position of sample (i, j, k).
    #[inline]
    pub fn point(&self, i: usize, j: usize, k: usize) -> Point3<f64> {
        self.origin + nalgebra::Vector3::new(i as f64, j as f64, k as f64) * self.spacing
    }

    /// Position of the sample with linear index `idx`.
    #[inline]
    pub fn point_of_index(&self, idx: usize) -> Point3<f64> {
        let nx = self.dims[0].max(1);
        let ny = self.dims[1].max(1);
        self.point(idx % nx, (idx / nx) % ny, idx / (nx * ny))
    }
}

/// Checks a grid spacing: finite and ≥ 0.1 mm.
pub fn check_spacing(spacing: f64) -> Result<(), HandError> {
    if spacing.is_finite() && spacing >= 1e-4 {
        Ok(())
    } else {
        Err(HandError::BadSpacing(spacing))
    }
}

/// Bytes per grid point: the `f64` sample.
pub const GRID_POINT_BYTES: f64 = 8.0;

/// Bytes per hand-mesh triangle from the grid to the hand patch: marching tetrahedra's
/// triangle (12, in a doubling `Vec`) and half a vertex (position, its edge-map entry), the
/// largest-component copy, the `SurfaceMesh` normals, and the hand patch's geodesic topology
/// (≈ 260 per face) with its marching workspace; 512 bounds the sum.
pub const HAND_TRIANGLE_BYTES: f64 = 512.0;

/// Triangles marching tetrahedra makes per h² of surface (h the spacing): 8.8–9.0 measured on
/// spheres against their analytic area (`marching::budget_tests`); 12 leaves room for less
/// favourable orientations. With the bodies' bounding-box areas in place of the union's area
/// (a sphere's box has 1.9× its area, overlapping bodies count twice) the estimate is 5.2–5.7×
/// the SAH's real meshes (`budgets::hand_mesh_estimate_bounds_the_mesh`).
pub const TRIANGLES_PER_CELL_AREA: f64 = 12.0;

/// Where the grid of [`signed_distance_grid`] lies and how big it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridLayout {
    pub origin: Point3<f64>,
    pub dims: [usize; 3],
    /// nx · ny · nz.
    pub points: usize,
    /// Σ over bodies of their bounding box's surface area (m²): a bound on the union's
    /// surface, since a convex body's surface is at most that of any convex set around it.
    pub box_area: f64,
}

impl GridLayout {
    /// Bytes of the grid and of the mesh marched from it (for the memory budget).
    pub fn bytes(&self, spacing: f64) -> f64 {
        self.points as f64 * GRID_POINT_BYTES
            + self.estimated_triangles(spacing) * HAND_TRIANGLE_BYTES
    }

    /// An upper estimate of the marched mesh's triangles.
    pub fn estimated_triangles(&self, spacing: f64) -> f64 {
        TRIANGLES_PER_CELL_AREA * self.box_area / (spacing * spacing)
    }
}

/// The grid layout of `bodies` at `spacing`, computed from their bounding boxes without
/// allocating the grid.
pub fn grid_layout(bodies: &[PosedBody], spacing: f64) -> Result<GridLayout, HandError> {
    check_spacing(spacing)?;
    let boxes: Vec<(Point3<f64>, Point3<f64>)> = bodies
        .iter()
        .map(|b| PosedSuperellipsoid::new(&b.shape, &b.pose).aabb())
        .collect();
    layout_of(&boxes, spacing)
}

fn layout_of(boxes: &[(Point3<f64>, Point3<f64>)], spacing: f64) -> Result<GridLayout, HandError> {
    let Some((lo, hi)) = boxes
        .iter()
        .copied()
        .reduce(|(a, b), (c, d)| (a.inf(&c), b.sup(&d)))
    else {
        return Err(HandError::EmptyMesh { spacing });
    };
    if !(lo
        .coords
        .iter()
        .chain(hi.coords.iter())
        .all(|v| v.is_finite()))
    {
        return Err(HandError::EmptyMesh { spacing });
    }
    let margin = MARGIN_CELLS as f64 * spacing;
    let origin = lo - nalgebra::Vector3::repeat(margin);
    let mut dims = [0usize; 3];
    let mut points: usize = 1;
    for (d, dim) in dims.iter_mut().enumerate() {
        let cells = ((hi[d] - lo[d] + 2.0 * margin) / spacing).ceil();
        if !(cells.is_finite() && cells < 1e7) {
            // Not GridTooLarge: its point count would be a saturated usize::MAX, printed as if
            // it had been counted.
            return Err(HandError::HandTooLarge {
                extent: hi[d] - lo[d],
                spacing,
                limit: MAX_GRID_POINTS,
            });
        }
        *dim = cells as usize + 1;
        points = points.saturating_mul(*dim);
    }
    let box_area = boxes
        .iter()
        .map(|(a, b)| {
            let e = b - a;
            2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
        })
        .sum();
    Ok(GridLayout {
        origin,
        dims,
        points,
        box_area,
    })
}

/// Checks the grid and mesh of `bodies` at `spacing` against `budget` (and the grid against
/// [`MAX_GRID_POINTS`]) without allocating either.
pub fn check_grid(
    bodies: &[PosedBody],
    spacing: f64,
    budget: &MemoryBudget,
) -> Result<GridLayout, HandError> {
    let layout = grid_layout(bodies, spacing)?;
    check_layout(&layout, spacing, budget)?;
    Ok(layout)
}

fn check_layout(layout: &GridLayout, spacing: f64, budget: &MemoryBudget) -> Result<(), HandError> {
    budget.check(Site::HandMesh, layout.bytes(spacing), || {
        let [nx, ny, nz] = layout.dims;
        format!(
            "a {nx} × {ny} × {nz} grid at spacing {spacing} m and about {:.2e} triangles",
            layout.estimated_triangles(spacing)
        )
    })?;
    if layout.points > MAX_GRID_POINTS {
        return Err(HandError::GridTooLarge {
            points: layout.points,
            spacing,
            limit: MAX_GRID_POINTS,
        });
    }
    Ok(())
}

/// The signed distance of the union of `bodies` on a grid of the given spacing. Exact zeros
/// are nudged to a tiny positive value so that no sample lies on the surface (they count as
/// outside), which keeps every iso-surface vertex strictly inside a grid edge. Within the
/// default [`MemoryBudget`].
pub fn signed_distance_grid(bodies: &[PosedBody], spacing: f64) -> Result<DistanceGrid, HandError> {
    signed_distance_grid_within(bodies, spacing, &MemoryBudget::default())
}

/// [`signed_distance_grid`] within `budget`: the grid's and the mesh's bytes
/// ([`GridLayout::bytes`]) are checked before the grid is allocated.
pub fn signed_distance_grid_within(
    bodies: &[PosedBody],
    spacing: f64,
    budget: &MemoryBudget,
) -> Result<DistanceGrid, HandError> {
    check_spacing(spacing)?;
    let posed: Vec<PosedSuperellipsoid> = bodies
        .iter()
        .map(|b| PosedSuperellipsoid::new(&b.shape, &b.pose))
        .collect();
    let boxes: Vec<(Point3<f64>, Point3<f64>)> = posed.iter().map(|p| p.aabb()).collect();
    let layout = layout_of(&boxes, spacing)?;
    check_layout(&layout, spacing, budget)?;
    let GridLayout {
        origin,
        dims,
        points,
        ..
    } = layout;
    let band = BAND_CELLS * spacing;
    let [nx, ny, _] = dims;
    let mut values = vec![band; points];
    // Index range of samples within `band` of [a, b] along axis d.
    let range = |a: f64, b: f64, d: usize| -> (usize, usize) {
        let first = ((a - band - origin[d]) / spacing).ceil().max(0.0) as usize;
        let last = ((b + band - origin[d]) / spacing).floor().max(-1.0);
        let last = if last < 0.0 {
            0
        } else {
            (last as usize + 1).min(dims[d])
        };
        (first.min(last), last)
    };
    values
        .par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(k, slab)| {
            let z = origin.z + k as f64 * spacing;
            for ((body, (blo, bhi)), posed_body) in posed.iter().zip(&boxes).zip(bodies) {
                if z < blo.z - band || z > bhi.z + band {
                    continue;
                }
                let (i0, i1) = range(blo.x, bhi.x, 0);
                let (j0, j1) = range(blo.y, bhi.y, 1);
                for j in j0..j1 {
                    let y = origin.y + j as f64 * spacing;
                    let row = j * nx;
                    // Only the samples of this row inside the body-frame box [−a − band,
                    // a + band] can be within the band (radial_distance_within rejects the
                    // rest): clip the row to that oriented box, padded by a sample for rounding.
                    let Some((xlo, xhi)) =
                        row_in_box(body, &posed_body.shape.semi_axes, band, y, z)
                    else {
                        continue;
                    };
                    let first = ((xlo - origin.x) / spacing).floor() - 1.0;
                    let last = ((xhi - origin.x) / spacing).ceil() + 2.0;
                    let i_first = if first > 0.0 { first as usize } else { 0 }.max(i0);
                    let i_last = if last > 0.0 { last as usize } else { 0 }.min(i1);
                    for i in i_first..i_last {
                        let p = Point3::new(origin.x + i as f64 * spacing, y, z);
                        let Some(d) = body.radial_distance_within(&p, band) else {
                            continue;
                        };
                        if let Some(v) = slab.get_mut(row + i) {
                            if d < *v {
                                *v = d;
                            }
                        }
                    }
                }
            }
            for v in slab.iter_mut() {
                if *v == 0.0 || v.is_nan() {
                    *v = f64::MIN_POSITIVE;
                }
            }
        });
    Ok(DistanceGrid {
        origin,
        spacing,
        dims,
        values,
    })
}

/// The x interval of the grid row (·, y, z) (root frame) inside the body-frame box
/// |q_d| ≤ a_d + band of `body`, or `None` when the row misses it.
fn row_in_box(
    body: &PosedSuperellipsoid,
    semi_axes: &[f64; 3],
    band: f64,
    y: f64,
    z: f64,
) -> Option<(f64, f64)> {
    let q0 = body.to_body(&Point3::new(0.0, y, z));
    let dir = body.to_body(&Point3::new(1.0, y, z)) - q0;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for d in 0..3 {
        let h = semi_axes[d] + band;
        if dir[d].abs() < 1e-12 {
            if q0[d].abs() > h {
                return None;
            }
        } else {
            let (t1, t2) = ((-h - q0[d]) / dir[d], (h - q0[d]) / dir[d]);
            lo = lo.max(t1.min(t2));
            hi = hi.min(t1.max(t2));
        }
    }
    (lo <= hi && lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use graspdb_schema::hand::Superellipsoid;
    use nalgebra::{Isometry3, Vector3};

    /// The oriented-box row clipping must not change a single sample: compare every grid value
    /// with the brute-force minimum over the bodies, for long bodies at oblique angles.
    #[test]
    fn row_clipping_matches_brute_force_on_oblique_bodies() {
        let body = |axes: [f64; 3], eps: [f64; 2], t: [f64; 3], axisangle: [f64; 3]| PosedBody {
            link: 0,
            body: 0,
            pose: Isometry3::new(Vector3::from(t), Vector3::from(axisangle)),
            shape: Superellipsoid {
                semi_axes: axes,
                exponents: eps,
                pose: Default::default(),
            },
        };
        let bodies = vec![
            body(
                [0.03, 0.006, 0.005],
                [0.4, 1.0],
                [0.0, 0.0, 0.0],
                [0.3, 0.7, 0.2],
            ),
            body(
                [0.004, 0.025, 0.007],
                [1.0, 0.3],
                [0.02, 0.01, -0.01],
                [-0.9, 0.1, 1.1],
            ),
        ];
        let spacing = 0.002;
        let grid = signed_distance_grid(&bodies, spacing).unwrap();
        let posed: Vec<PosedSuperellipsoid> = bodies
            .iter()
            .map(|b| PosedSuperellipsoid::new(&b.shape, &b.pose))
            .collect();
        let band = BAND_CELLS * spacing;
        let mut within = 0;
        for (idx, &v) in grid.values.iter().enumerate() {
            let p = grid.point_of_index(idx);
            let mut want = band;
            for b in &posed {
                if let Some(d) = b.radial_distance_within(&p, band) {
                    want = want.min(d);
                }
            }
            if want == 0.0 || want.is_nan() {
                want = f64::MIN_POSITIVE;
            }
            if want < band {
                within += 1;
            }
            assert_eq!(v, want, "sample {idx} at {p}");
        }
        assert!(within > 1000, "{within} samples within the band");
    }
}
