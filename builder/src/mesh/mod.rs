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

/// The closed box [lo, hi] as 8 corners and 12 outward triangles. Corner c is at the low or
/// high end of axis k as bit k of c is 0 or 1 (c & 1: x, c & 2: y, c & 4: z); two triangles
/// per face, the faces normal to z, then y, then x, each low side first.
pub fn cuboid_surface(lo: [f64; 3], hi: [f64; 3]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let corners = (0..8u32)
        .map(|c| {
            Point3::from(Vector3::from_fn(|k, _| {
                if c >> k & 1 == 0 {
                    lo[k]
                } else {
                    hi[k]
                }
            }))
        })
        .collect();
    let mut triangles = Vec::with_capacity(12);
    for axis in [2, 1, 0] {
        // (axis, u, v) is right-handed, so base → u → u+v → v turns counter-clockwise seen
        // from the high side: outward there, and reversed on the low side.
        let (u, v) = (1 << ((axis + 1) % 3), 1 << ((axis + 2) % 3));
        for base in [0, 1 << axis] {
            let q = if base == 0 {
                [base, base | v, base | u | v, base | u]
            } else {
                [base, base | u, base | u | v, base | v]
            };
            triangles.extend([[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
        }
    }
    (corners, triangles)
}

/// The outward triangles of a closed surface listed from its top: vertex 0 is the top (+z)
/// pole, then `rings` rings of `around` vertices each (counter-clockwise seen from +z, ring 0
/// next to the top), then the bottom pole. A fan at each pole (top, then bottom, per
/// segment), then two triangles per quad, ring by ring.
pub fn pole_ring_triangles(rings: usize, around: usize) -> Vec<[u32; 3]> {
    let at = |i: usize, j: usize| (1 + i * around + j % around) as u32;
    let bottom = (1 + rings * around) as u32;
    let mut triangles = Vec::with_capacity(2 * around * rings);
    for j in 0..around {
        triangles.push([0, at(0, j), at(0, j + 1)]);
        triangles.push([bottom, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    for i in 0..rings - 1 {
        for j in 0..around {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    triangles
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuboid_surface_is_closed_and_outward() {
        let (lo, hi) = ([-1.0, 0.5, 2.0], [3.0, 1.0, 2.5]);
        let (corners, triangles) = cuboid_surface(lo, hi);
        for (c, p) in corners.iter().enumerate() {
            for k in 0..3 {
                assert_eq!(p[k], if c >> k & 1 == 0 { lo[k] } else { hi[k] });
            }
        }
        let mesh = SurfaceMesh::new(corners, triangles);
        assert_eq!(mesh.triangles.len(), 12);
        // Volume 4 · 0.5 · 0.5, and every face normal is one of the six axis directions
        // pointing away from the centre.
        assert!((mesh.signed_volume() - 1.0).abs() < 1e-12);
        let centre = Point3::new(1.0, 0.75, 2.25);
        for f in 0..12 {
            let n = mesh.face_normal(f).normalize();
            let [a, _, _] = mesh.triangles[f];
            assert!((n.abs().max() - 1.0).abs() < 1e-12, "{n}");
            assert!(n.dot(&(mesh.positions[a as usize] - centre)) > 0.0);
        }
    }
}
