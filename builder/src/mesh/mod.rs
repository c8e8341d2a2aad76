//! Triangle meshes: the [`SurfaceMesh`] every stage shares, file input, clean-up and sampling.

pub mod cleanup;
pub mod io;
pub mod ply_write;
pub mod raw;
pub mod sampling;
pub mod scale;

use nalgebra::{Point3, Vector3};

/// A welded triangle mesh with area-weighted unit vertex normals.
///
/// Invariants (established by whoever builds one): every index is in range, no face is
/// degenerate, faces are consistently oriented (outward where the mesh is closed), and
/// `normals.len() == positions.len()`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SurfaceMesh {
    pub positions: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    pub normals: Vec<Vector3<f64>>,
}

impl SurfaceMesh {
    /// Builds a mesh from welded positions and oriented triangles, computing area-weighted
    /// vertex normals. Vertices that touch no face get a zero normal.
    pub fn new(positions: Vec<Point3<f64>>, triangles: Vec<[u32; 3]>) -> SurfaceMesh {
        let normals = area_weighted_normals(&positions, &triangles);
        SurfaceMesh {
            positions,
            triangles,
            normals,
        }
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Unnormalised face normal (twice the area vector) of face `f`.
    pub fn face_normal(&self, f: usize) -> Vector3<f64> {
        let [a, b, c] = self.triangles[f];
        let (a, b, c) = (
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        );
        (b - a).cross(&(c - a))
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|f| 0.5 * self.face_normal(f).norm())
            .sum()
    }

    /// Signed enclosed volume (positive for a closed, outward-oriented mesh).
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let a = self.positions[t[0] as usize].coords;
                let b = self.positions[t[1] as usize].coords;
                let c = self.positions[t[2] as usize].coords;
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// Axis-aligned bounding box, or `None` for an empty mesh.
    pub fn bounding_box(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))),
        )
    }

    /// Applies `f` to every position and recomputes the normals.
    pub fn map_positions(&mut self, f: impl Fn(&Point3<f64>) -> Point3<f64>) {
        for p in &mut self.positions {
            *p = f(p);
        }
        self.normals = area_weighted_normals(&self.positions, &self.triangles);
    }
}

/// Area-weighted unit vertex normals: the sum of the incident face area vectors, normalised.
pub fn area_weighted_normals(
    positions: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> Vec<Vector3<f64>> {
    let mut normals = vec![Vector3::zeros(); positions.len()];
    for t in triangles {
        let (a, b, c) = (
            positions[t[0] as usize],
            positions[t[1] as usize],
            positions[t[2] as usize],
        );
        let n = (b - a).cross(&(c - a));
        for &v in t {
            normals[v as usize] += n;
        }
    }
    for n in &mut normals {
        let len = n.norm();
        if len > 0.0 {
            *n /= len;
        }
    }
    normals
}
