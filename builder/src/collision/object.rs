//! The object's collision model: a parry `TriMesh` for inside tests, and a dense set of surface
//! points (≤ `spacing` apart) with normals in a uniform grid for contacts and penetration.

use super::convert::{point_from_parry, point_to_parry};
use super::CollisionError;
use crate::budget::{MemoryBudget, Site};
use crate::mesh::SurfaceMesh;
use nalgebra::{Point3, Vector3};
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

/// Surface points beyond this count are refused whatever the budget: the grid indexes
/// points with `u32` (a 0.3 m object at 2 mm has ~10⁵).
const MAX_SURFACE_POINTS: usize = u32::MAX as usize;

/// Bytes per surface point: position and normal (2 × 24), the grid's cell key (8) and its
/// sorted index (4); 64 with round-up.
pub const SURFACE_POINT_BYTES: f64 = 64.0;

/// Bytes per face of the parry `TriMesh` built for inside tests: its copy of the vertices and
/// indices, the BVH (about two nodes of 40–60 bytes per leaf) and the pseudo-normals of
/// ORIENTED (face, edge and vertex normals); 256 bounds them.
pub const TRIMESH_FACE_BYTES: f64 = 256.0;

/// The object as the final configuration sees it (object frame).
#[derive(Clone)]
pub struct ObjectModel {
    /// ORIENTED | MERGE_DUPLICATE_VERTICES: pseudo-normals make `contains` a true inside test.
    pub trimesh: TriMesh,
    /// Surface points: every vertex, points along every edge and inside every face, no two
    /// neighbours further apart than the spacing.
    pub points: Vec<Point3<f64>>,
    /// Outward unit normals of `points` (interpolated vertex normals).
    pub normals: Vec<Vector3<f64>>,
    /// Volume centroid (area centroid when the mesh encloses no volume).
    pub centroid: Point3<f64>,
    /// Largest vertex distance from the centroid: the torque scale (GraspIt's convention).
    pub max_radius: f64,
    /// Axis-aligned bounds of the mesh.
    pub lower: Point3<f64>,
    pub upper: Point3<f64>,
    grid: PointGrid,
}

impl std::fmt::Debug for ObjectModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ObjectModel")
            .field("points", &self.points.len())
            .field("centroid", &self.centroid)
            .field("max_radius", &self.max_radius)
            .finish()
    }
}

impl ObjectModel {
    /// Builds the model of a welded, outward-oriented mesh with surface points ≤ `spacing`
    /// apart along edges and across faces, within the default [`MemoryBudget`].
    pub fn new(mesh: &SurfaceMesh, spacing: f64) -> Result<ObjectModel, CollisionError> {
        ObjectModel::within(mesh, spacing, &MemoryBudget::default())
    }

    /// [`ObjectModel::new`] within `budget`: the surface points are counted (exactly, as
    /// they will be made) before anything of their size, or the `TriMesh`, is allocated.
    pub fn within(
        mesh: &SurfaceMesh,
        spacing: f64,
        budget: &MemoryBudget,
    ) -> Result<ObjectModel, CollisionError> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(CollisionError::Spacing(spacing));
        }
        let n = mesh.positions.len();
        if mesh.triangles.is_empty() || n == 0 {
            return Err(CollisionError::Mesh("no triangles".into()));
        }
        if mesh.normals.len() != n {
            return Err(CollisionError::Mesh(format!(
                "{} normals for {} vertices",
                mesh.normals.len(),
                n
            )));
        }
        if let Some(t) = mesh
            .triangles
            .iter()
            .find(|t| t.iter().any(|&i| i as usize >= n))
        {
            return Err(CollisionError::Mesh(format!(
                "triangle {t:?} indexes past {n} vertices"
            )));
        }
        if mesh
            .positions
            .iter()
            .any(|p| !p.iter().all(|v| v.is_finite()))
        {
            return Err(CollisionError::Mesh("a vertex is not finite".into()));
        }
        let (lower, upper) = mesh
            .bounding_box()
            .ok_or_else(|| CollisionError::Mesh("no vertices".into()))?;
        let count = surface_point_count(mesh, spacing, budget)?;
        let verts = mesh.positions.iter().map(point_to_parry).collect();
        let trimesh = TriMesh::with_flags(
            verts,
            mesh.triangles.clone(),
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .map_err(|e| CollisionError::Mesh(format!("parry TriMesh: {e}")))?;

        let centroid = centroid(mesh);
        let max_radius = mesh
            .positions
            .iter()
            .map(|p| (p - centroid).norm())
            .fold(0.0, f64::max);

        let (points, normals) = sample_surface(mesh, spacing, count);
        let grid = PointGrid::new(&points, (3.0 * spacing).max(1e-4));
        Ok(ObjectModel {
            trimesh,
            points,
            normals,
            centroid,
            max_radius,
            lower,
            upper,
            grid,
        })
    }

    /// True when `p` is inside the closed object (parry's pseudo-normal inside test).
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        self.trimesh.contains_local_point(point_to_parry(p))
    }

    /// Distance from `p` to the object surface, and whether `p` is inside.
    pub fn surface_distance(&self, p: &Point3<f64>) -> (f64, bool) {
        // One BVH descent: the projection onto the surface also classifies `p` by the
        // pseudo-normal of the closest feature, which is exactly what `contains` does (parry's
        // `TriMesh::contains_local_point` is this query's `is_inside` when ORIENTED).
        let (proj, _) = self
            .trimesh
            .project_local_point_and_get_location(point_to_parry(p), false);
        let q = point_from_parry(proj.point);
        ((q - p).norm(), proj.is_inside)
    }

    /// Calls `visit(i)` for every surface point index whose point lies in the box
    /// [`lo`, `hi`] (a superset by up to one grid cell); stops early when `visit` returns
    /// `false`. Returns `false` when stopped early.
    pub fn for_points_in_box(
        &self,
        lo: &Point3<f64>,
        hi: &Point3<f64>,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        self.for_cells_in_box(lo, hi, |_, _, idx| idx.iter().all(|&i| visit(i as usize)))
    }

    /// Calls `visit(centre, radius, indices)` for every non-empty grid cell meeting the box
    /// [`lo`, `hi`]: every point of `indices` lies within `radius` of `centre`, so a caller can
    /// reject a whole cell with one test. Stops early when `visit` returns `false`; returns
    /// `false` when stopped early.
    pub fn for_cells_in_box(
        &self,
        lo: &Point3<f64>,
        hi: &Point3<f64>,
        mut visit: impl FnMut(&Point3<f64>, f64, &[u32]) -> bool,
    ) -> bool {
        let lo = lo.sup(&self.lower);
        let hi = hi.inf(&self.upper);
        if lo.x > hi.x || lo.y > hi.y || lo.z > hi.z {
            return true;
        }
        let g = &self.grid;
        let a = g.cell(&lo);
        let b = g.cell(&hi);
        let h = 0.5 * g.cell;
        let radius = h * 3f64.sqrt();
        for i in a[0]..=b[0] {
            for j in a[1]..=b[1] {
                let row = (i * g.dims[1] + j) * g.dims[2];
                for k in a[2]..=b[2] {
                    let (Some(&s), Some(&e)) = (g.starts.get(row + k), g.starts.get(row + k + 1))
                    else {
                        continue;
                    };
                    if s == e {
                        continue;
                    }
                    let Some(idx) = g.order.get(s as usize..e as usize) else {
                        continue;
                    };
                    let centre = Point3::new(
                        (g.first[0] + i as i64) as f64 * g.cell + h,
                        (g.first[1] + j as i64) as f64 * g.cell + h,
                        (g.first[2] + k as i64) as f64 * g.cell + h,
                    );
                    if !visit(&centre, radius, idx) {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// Cells beyond this count make the grid coarser (a 0.3 m object at 6 mm cells has ~10⁵).
const MAX_GRID_CELLS: usize = 1 << 23;

/// Points bucketed by a dense uniform grid over the points' bounds: `order` holds point
/// indices sorted by cell, cell `c`'s points are `order[starts[c]..starts[c + 1]]`.
#[derive(Clone)]
struct PointGrid {
    cell: f64,
    /// Absolute index (⌊x / cell⌋, …) of the grid's first cell.
    first: [i64; 3],
    dims: [usize; 3],
    starts: Vec<u32>,
    order: Vec<u32>,
}

impl PointGrid {
    fn new(points: &[Point3<f64>], cell: f64) -> PointGrid {
        let mut cell = cell;
        let (lo, hi) = points.iter().fold(
            (
                Point3::from([f64::INFINITY; 3]),
                Point3::from([f64::NEG_INFINITY; 3]),
            ),
            |(lo, hi), p| (lo.inf(p), hi.sup(p)),
        );
        if points.is_empty() {
            return PointGrid {
                cell,
                first: [0; 3],
                // One empty cell, so `cell`'s clamp range is never empty.
                dims: [1; 3],
                starts: vec![0, 0],
                order: Vec::new(),
            };
        }
        let (first, dims) = loop {
            let first = [
                (lo.x / cell).floor() as i64,
                (lo.y / cell).floor() as i64,
                (lo.z / cell).floor() as i64,
            ];
            let last = [
                (hi.x / cell).floor() as i64,
                (hi.y / cell).floor() as i64,
                (hi.z / cell).floor() as i64,
            ];
            let dims = [0, 1, 2].map(|a| (last[a] - first[a] + 1).max(1) as usize);
            if dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]) <= MAX_GRID_CELLS {
                break (first, dims);
            }
            cell *= 2.0;
        };
        let mut grid = PointGrid {
            cell,
            first,
            dims,
            starts: Vec::new(),
            order: Vec::new(),
        };
        let keys: Vec<usize> = points.iter().map(|p| grid.linear(&grid.cell(p))).collect();
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0u32; n_cells + 1];
        for &k in &keys {
            counts[k + 1] += 1;
        }
        for c in 0..n_cells {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut order = vec![0u32; points.len()];
        for (i, &k) in keys.iter().enumerate() {
            order[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        grid.starts = counts;
        grid.order = order;
        grid
    }

    /// The cell of `p`, clamped into the grid.
    fn cell(&self, p: &Point3<f64>) -> [usize; 3] {
        [0, 1, 2].map(|a| {
            let k = (p[a] / self.cell).floor() as i64 - self.first[a];
            k.clamp(0, (self.dims[a] as i64 - 1).max(0)) as usize
        })
    }

    fn linear(&self, c: &[usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }
}

/// Volume centroid of a closed mesh (divergence theorem over the faces' tetrahedra with the
/// origin); the area centroid when the signed volume is not positive.
fn centroid(mesh: &SurfaceMesh) -> Point3<f64> {
    let mut vol = 0.0;
    let mut acc = Vector3::zeros();
    let mut area = 0.0;
    let mut area_acc = Vector3::zeros();
    for t in &mesh.triangles {
        let a = mesh.positions[t[0] as usize].coords;
        let b = mesh.positions[t[1] as usize].coords;
        let c = mesh.positions[t[2] as usize].coords;
        let v = a.dot(&b.cross(&c)) / 6.0;
        vol += v;
        acc += v * (a + b + c) / 4.0;
        let ar = 0.5 * (b - a).cross(&(c - a)).norm();
        area += ar;
        area_acc += ar * (a + b + c) / 3.0;
    }
    if vol > 1e-18 {
        Point3::from(acc / vol)
    } else if area > 0.0 {
        Point3::from(area_acc / area)
    } else {
        Point3::origin()
    }
}

/// Surface points and their unit normals.
type SurfaceSamples = (Vec<Point3<f64>>, Vec<Vector3<f64>>);

fn unit_or(n: Vector3<f64>, fallback: Vector3<f64>) -> Vector3<f64> {
    let l = n.norm();
    if l > 1e-12 {
        n / l
    } else {
        fallback
    }
}

/// Bytes of an [`ObjectModel`] whose surface holds `points` points, whose mesh has `faces`
/// faces and whose point grid has `cells` cells (two `u32` tables of cells + 1), for the
/// budget.
pub fn model_bytes(points: f64, faces: usize, cells: f64) -> f64 {
    points * SURFACE_POINT_BYTES + faces as f64 * TRIMESH_FACE_BYTES + (cells + 1.0) * 8.0
}

/// Cells of the point grid [`ObjectModel::new`] makes over a mesh of extent `lo`..`hi`: 3 ×
/// spacing cells over the box, at most [`MAX_GRID_CELLS`] (the grid coarsens beyond).
fn grid_cells(lo: &Point3<f64>, hi: &Point3<f64>, spacing: f64) -> f64 {
    let cell = (3.0 * spacing).max(1e-4);
    let cells: f64 = (0..3)
        .map(|a| ((hi[a] - lo[a]) / cell).floor() + 2.0)
        .product();
    cells.min(MAX_GRID_CELLS as f64)
}

/// How many points [`ObjectModel::within`] puts on the surface at `spacing`: every vertex,
/// ⌈len/spacing⌉ − 1 per edge (each edge once), and (n − 1)(n − 2)/2 inside each face with
/// n = ⌈longest side/spacing⌉. Counted before anything of that size is allocated, and refused
/// as soon as the running count is over `budget` (a 100 mm cube read as 100 m asks for ~10¹⁰
/// points; one triangle alone can be over).
pub fn surface_point_count(
    mesh: &SurfaceMesh,
    spacing: f64,
    budget: &MemoryBudget,
) -> Result<usize, CollisionError> {
    let pos = &mesh.positions;
    let faces = mesh.triangles.len();
    let cells = mesh
        .bounding_box()
        .map_or(1.0, |(lo, hi)| grid_cells(&lo, &hi, spacing));
    let over = |total: f64| {
        budget
            .check(
                Site::SurfacePoints,
                model_bytes(total, faces, cells),
                || {
                    format!(
                        "at least {total:.3e} points at spacing {spacing} m, {faces} faces; \
                         counting stops once over"
                    )
                },
            )
            .map_err(CollisionError::Budget)
    };
    let mut edges = std::collections::HashSet::new();
    let mut total = pos.len() as f64;
    over(total)?;
    for t in &mesh.triangles {
        let p3 = [pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]];
        let mut longest: f64 = 0.0;
        for e in 0..3 {
            let (i, j) = (t[e], t[(e + 1) % 3]);
            let len = (p3[(e + 1) % 3] - p3[e]).norm();
            longest = longest.max(len);
            if edges.insert((i.min(j), i.max(j))) {
                total += ((len / spacing).ceil() - 1.0).max(0.0);
            }
        }
        let n = (longest / spacing).ceil();
        total += ((n - 1.0) * (n - 2.0) / 2.0).max(0.0);
        over(total)?;
        if total > MAX_SURFACE_POINTS as f64 {
            return Err(CollisionError::Mesh(format!(
                "more than {MAX_SURFACE_POINTS} surface points at spacing {spacing} m"
            )));
        }
    }
    Ok(total as usize)
}

/// Vertices, plus points along each edge (once per edge) and inside each face, so that no
/// point of the surface is further than `spacing` from a sample along edges and across faces.
/// `total` is [`surface_point_count`]'s count (checked against the budget).
fn sample_surface(mesh: &SurfaceMesh, spacing: f64, total: usize) -> SurfaceSamples {
    let pos = &mesh.positions;
    let nor = &mesh.normals;
    let mut points: Vec<Point3<f64>> = Vec::with_capacity(total);
    let mut normals: Vec<Vector3<f64>> = Vec::with_capacity(total);
    points.extend_from_slice(pos);
    normals.extend_from_slice(nor);
    let mut edges = std::collections::HashSet::new();
    for (f, t) in mesh.triangles.iter().enumerate() {
        let fnormal = unit_or(mesh.face_normal(f), Vector3::z());
        for e in 0..3 {
            let (i, j) = (t[e], t[(e + 1) % 3]);
            if !edges.insert((i.min(j), i.max(j))) {
                continue;
            }
            let (a, b) = (pos[i as usize], pos[j as usize]);
            let n = ((b - a).norm() / spacing).ceil() as usize;
            for s in 1..n {
                let w = s as f64 / n as f64;
                points.push(a + (b - a) * w);
                normals.push(unit_or(
                    nor[i as usize] * (1.0 - w) + nor[j as usize] * w,
                    fnormal,
                ));
            }
        }
        let [a, b, c] = [pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]];
        let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
        let n = (longest / spacing).ceil() as usize;
        // Interior barycentric lattice points (i, j, k ≥ 1, i + j + k = n): neighbours are
        // longest/n ≤ spacing apart.
        for i in 1..n {
            for j in 1..n.saturating_sub(i) {
                let k = n - i - j;
                if k == 0 {
                    continue;
                }
                let (wa, wb, wc) = (
                    i as f64 / n as f64,
                    j as f64 / n as f64,
                    k as f64 / n as f64,
                );
                points.push(Point3::from(a.coords * wa + b.coords * wb + c.coords * wc));
                normals.push(unit_or(
                    nor[t[0] as usize] * wa + nor[t[1] as usize] * wb + nor[t[2] as usize] * wc,
                    fnormal,
                ));
            }
        }
    }
    (points, normals)
}
