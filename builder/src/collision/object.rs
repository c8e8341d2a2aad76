//! The object's collision model: a parry `TriMesh` for inside tests, and a dense set of surface
//! points (≤ `spacing` apart) with normals in a uniform grid for contacts and penetration.

use super::convert::{point_from_parry, point_to_parry};
use super::CollisionError;
use crate::mesh::SurfaceMesh;
use nalgebra::{Point3, Vector3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use std::collections::HashMap;

/// Surface points beyond this count are refused (a 0.3 m object at 2 mm has ~10⁵).
const MAX_SURFACE_POINTS: usize = 20_000_000;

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
    /// apart along edges and across faces.
    pub fn new(mesh: &SurfaceMesh, spacing: f64) -> Result<ObjectModel, CollisionError> {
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

        let (points, normals) = sample_surface(mesh, spacing)?;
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
        let proj = self.trimesh.project_local_point(point_to_parry(p), false);
        let q = point_from_parry(proj.point);
        let inside = self.contains(p);
        ((q - p).norm(), inside)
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
        let lo = lo.sup(&self.lower);
        let hi = hi.inf(&self.upper);
        if lo.x > hi.x || lo.y > hi.y || lo.z > hi.z {
            return true;
        }
        let a = self.grid.cell(&lo);
        let b = self.grid.cell(&hi);
        for i in a[0]..=b[0] {
            for j in a[1]..=b[1] {
                for k in a[2]..=b[2] {
                    if let Some(range) = self.grid.cells.get(&[i, j, k]) {
                        for &idx in &self.grid.order[range.0..range.1] {
                            if !visit(idx as usize) {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }
}

/// Points bucketed by a uniform grid: `order` holds point indices sorted by cell.
#[derive(Clone)]
struct PointGrid {
    cell: f64,
    cells: HashMap<[i64; 3], (usize, usize)>,
    order: Vec<u32>,
}

impl PointGrid {
    fn new(points: &[Point3<f64>], cell: f64) -> PointGrid {
        let key = |p: &Point3<f64>| {
            [
                (p.x / cell).floor() as i64,
                (p.y / cell).floor() as i64,
                (p.z / cell).floor() as i64,
            ]
        };
        let mut keyed: Vec<([i64; 3], u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (key(p), i as u32))
            .collect();
        keyed.sort_unstable();
        let mut cells = HashMap::new();
        let mut start = 0;
        for i in 1..=keyed.len() {
            if i == keyed.len() || keyed[i].0 != keyed[start].0 {
                cells.insert(keyed[start].0, (start, i));
                start = i;
            }
        }
        PointGrid {
            cell,
            cells,
            order: keyed.into_iter().map(|(_, i)| i).collect(),
        }
    }

    fn cell(&self, p: &Point3<f64>) -> [i64; 3] {
        [
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
            (p.z / self.cell).floor() as i64,
        ]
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

/// Vertices, plus points along each edge (once per edge) and inside each face, so that no
/// point of the surface is further than `spacing` from a sample along edges and across faces.
fn sample_surface(mesh: &SurfaceMesh, spacing: f64) -> Result<SurfaceSamples, CollisionError> {
    let pos = &mesh.positions;
    let nor = &mesh.normals;
    let mut points: Vec<Point3<f64>> = pos.clone();
    let mut normals: Vec<Vector3<f64>> = nor.clone();
    let too_many = || {
        CollisionError::Mesh(format!(
            "more than {MAX_SURFACE_POINTS} surface points at spacing {spacing} m"
        ))
    };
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
        if points.len() > MAX_SURFACE_POINTS {
            return Err(too_many());
        }
    }
    Ok((points, normals))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed axis-aligned box [0, s]³, outward.
    fn cube(s: f64) -> SurfaceMesh {
        let p = |x: f64, y: f64, z: f64| Point3::new(x * s, y * s, z * s);
        let positions = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        let triangles = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        SurfaceMesh::new(positions, triangles)
    }

    #[test]
    fn cube_model_inside_centroid_and_spacing() {
        let m = ObjectModel::new(&cube(0.1), 0.002).unwrap();
        assert!((m.centroid - Point3::new(0.05, 0.05, 0.05)).norm() < 1e-12);
        assert!((m.max_radius - 0.05 * 3f64.sqrt()).abs() < 1e-12);
        assert!(m.contains(&Point3::new(0.05, 0.05, 0.05)));
        assert!(!m.contains(&Point3::new(0.15, 0.05, 0.05)));
        // Every point of a face is within `spacing` of a sample (probe a few).
        for probe in [
            Point3::new(0.0313, 0.0771, 0.0),
            Point3::new(0.1, 0.0501, 0.0999),
            Point3::new(0.0007, 0.1, 0.0333),
        ] {
            let nearest = m
                .points
                .iter()
                .map(|q| (q - probe).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest <= 0.002, "{probe}: {nearest}");
        }
        // The grid query returns exactly the points in a box (checked by brute force).
        let (lo, hi) = (
            Point3::new(0.02, 0.03, -0.01),
            Point3::new(0.04, 0.05, 0.01),
        );
        let mut got = Vec::new();
        m.for_points_in_box(&lo, &hi, |i| {
            let p = m.points[i];
            if p.x >= lo.x
                && p.y >= lo.y
                && p.z >= lo.z
                && p.x <= hi.x
                && p.y <= hi.y
                && p.z <= hi.z
            {
                got.push(i);
            }
            true
        });
        got.sort();
        let want: Vec<usize> = (0..m.points.len())
            .filter(|&i| {
                let p = m.points[i];
                p.x >= lo.x
                    && p.y >= lo.y
                    && p.z >= lo.z
                    && p.x <= hi.x
                    && p.y <= hi.y
                    && p.z <= hi.z
            })
            .collect();
        assert_eq!(got, want);
        assert!(!want.is_empty());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(ObjectModel::new(&SurfaceMesh::default(), 0.002).is_err());
        assert!(ObjectModel::new(&cube(0.1), 0.0).is_err());
        assert!(ObjectModel::new(&cube(0.1), f64::NAN).is_err());
    }
}
