//! Iso-surface extraction at zero: marching tetrahedra on the 6-tetrahedron (Kuhn /
//! Freudenthal) split of every grid cube, the variant of marching cubes (paper §III-A step 3,
//! Lorensen & Cline) chosen here because it has no ambiguous cases.
//!
//! Every cube is split into the six tetrahedra that share its main diagonal (0,0,0)–(1,1,1).
//! Neighbouring cubes split their common face along the same diagonal, so the tetrahedra form
//! a consistent triangulation of space and the field, linearly interpolated on it, is a
//! piecewise-linear function. Its zero set, for grid values that are never exactly zero
//! (guaranteed by [`super::signed_distance`]) and positive on the grid boundary, is a closed,
//! oriented 2-manifold. One vertex is created per sign-changing grid edge (keyed by its two
//! samples), so the mesh comes out welded. Triangles are oriented combinatorially from each
//! tetrahedron's positive orientation, so normals point from negative (inside) to positive
//! (outside) values.

use super::signed_distance::DistanceGrid;
use nalgebra::Point3;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A multiplicative hasher for the (sample, sample) edge keys: SipHash is needlessly slow
/// here and the keys are not adversarial.
#[derive(Default)]
struct EdgeHasher(u64);

impl Hasher for EdgeHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// Corner `c` of a cube is at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
/// The six tetrahedra of the Kuhn split, one per axis permutation, each listed with positive
/// orientation (odd permutations have their last two corners swapped).
pub const TETRAHEDRA: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 1, 7, 5],
    [0, 4, 7, 6],
    [0, 2, 7, 3],
];

/// Even permutations of (0, 1, 2, 3) starting with each corner.
const EVEN_FROM: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]];

/// Interpolation parameters are kept this far from the edge ends. With 1e-6 (once used
/// here) every vertex around a sample that is nearly zero sat within 2 nm of it: faces of zero
/// area, and vertices that coincide once written in f32 or welded by position, leaving edges
/// shared by 4 to 10 faces. At 1e-3 the vertices of different edges stay ≥ 1 µm apart for a
/// 2 mm grid.
const T_MIN: f64 = 1e-3;
/// Samples closer to zero than this fraction of the spacing are interpolated as if they were
/// exactly this far (keeping their sign), so that no vertex is pulled onto a grid sample.
const SNAP: f64 = 1e-2;

fn parity(p: [usize; 4]) -> bool {
    let mut inversions = 0;
    for a in 0..4 {
        for b in a + 1..4 {
            if p[a] > p[b] {
                inversions += 1;
            }
        }
    }
    inversions % 2 == 0
}

/// Zero level set of `grid` as welded positions and outward-oriented triangles (negative
/// values inside). Samples equal to zero count as outside.
pub fn marching_tetrahedra(grid: &DistanceGrid) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let [nx, ny, nz] = grid.dims;
    let mut positions: Vec<Point3<f64>> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    if nx < 2 || ny < 2 || nz < 2 || grid.values.len() < nx * ny * nz {
        return (positions, triangles);
    }
    let mut edge_vertex: HashMap<(usize, usize), u32, BuildHasherDefault<EdgeHasher>> =
        HashMap::default();
    let values = &grid.values;
    let delta = SNAP * grid.spacing;
    // Inside is `v < 0`; the snapped value keeps that sign.
    let snap = |v: f64| {
        if v.abs() >= delta {
            v
        } else if v < 0.0 {
            -delta
        } else {
            delta
        }
    };
    let corner_offset = |c: usize| (c & 1) + nx * (((c >> 1) & 1) + ny * ((c >> 2) & 1));

    let mut vertex = |a: usize, b: usize, positions: &mut Vec<Point3<f64>>| -> u32 {
        let key = if a < b { (a, b) } else { (b, a) };
        *edge_vertex.entry(key).or_insert_with(|| {
            let (va, vb) = (snap(values[a]), snap(values[b]));
            let t = (va / (va - vb)).clamp(T_MIN, 1.0 - T_MIN);
            let (pa, pb) = (grid.point_of_index(a), grid.point_of_index(b));
            positions.push(pa + (pb - pa) * t);
            (positions.len() - 1) as u32
        })
    };

    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let base = grid.index(i, j, k);
                let corners: [usize; 8] = std::array::from_fn(|c| base + corner_offset(c));
                let inside: [bool; 8] = std::array::from_fn(|c| values[corners[c]] < 0.0);
                let n_in = inside.iter().filter(|&&b| b).count();
                if n_in == 0 || n_in == 8 {
                    continue;
                }
                for tet in &TETRAHEDRA {
                    let g: [usize; 4] = std::array::from_fn(|t| corners[tet[t]]);
                    let ins: [bool; 4] = std::array::from_fn(|t| inside[tet[t]]);
                    let count = ins.iter().filter(|&&b| b).count();
                    match count {
                        1 | 3 => {
                            // The lone vertex (inside for 1, outside for 3), then an even
                            // permutation: the triangle (e01, e02, e03) faces away from it.
                            let lone = ins.iter().position(|&b| b == (count == 1)).unwrap_or(0);
                            let [v, x, y, z] = EVEN_FROM[lone];
                            let ex = vertex(g[v], g[x], &mut positions);
                            let ey = vertex(g[v], g[y], &mut positions);
                            let ez = vertex(g[v], g[z], &mut positions);
                            if count == 1 {
                                triangles.push([ex, ey, ez]);
                            } else {
                                triangles.push([ex, ez, ey]);
                            }
                        }
                        2 => {
                            let mut ii = (0..4).filter(|&t| ins[t]);
                            let mut oo = (0..4).filter(|&t| !ins[t]);
                            let (i1, i2) = (ii.next().unwrap_or(0), ii.next().unwrap_or(1));
                            let (mut o1, mut o2) = (oo.next().unwrap_or(2), oo.next().unwrap_or(3));
                            if !parity([i1, i2, o1, o2]) {
                                std::mem::swap(&mut o1, &mut o2);
                            }
                            let q0 = vertex(g[i1], g[o1], &mut positions);
                            let q1 = vertex(g[i1], g[o2], &mut positions);
                            let q2 = vertex(g[i2], g[o2], &mut positions);
                            let q3 = vertex(g[i2], g[o1], &mut positions);
                            triangles.push([q0, q1, q2]);
                            triangles.push([q0, q2, q3]);
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    (positions, triangles)
}

/// Splits a triangle soup into edge-connected components and keeps the one with the most
/// triangles. Returns the compacted mesh and how many components were dropped.
pub fn largest_component(
    positions: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> (Vec<Point3<f64>>, Vec<[u32; 3]>, usize) {
    let n = positions.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let valid = |t: &[u32; 3]| t.iter().all(|&v| (v as usize) < n);
    for t in triangles.iter().filter(|t| valid(t)) {
        let a = find(&mut parent, t[0] as usize);
        for &v in &t[1..] {
            let b = find(&mut parent, v as usize);
            if a != b {
                parent[b] = a;
            }
        }
    }
    let mut count: HashMap<usize, usize> = HashMap::new();
    for t in triangles.iter().filter(|t| valid(t)) {
        *count.entry(find(&mut parent, t[0] as usize)).or_default() += 1;
    }
    let Some((&best, _)) = count
        .iter()
        .max_by_key(|(&root, &c)| (c, std::cmp::Reverse(root)))
    else {
        return (Vec::new(), Vec::new(), 0);
    };
    let dropped = count.len() - 1;
    let mut remap = vec![u32::MAX; n];
    let mut out_pos = Vec::new();
    let mut out_tri = Vec::new();
    for t in triangles.iter().filter(|t| valid(t)) {
        if find(&mut parent, t[0] as usize) != best {
            continue;
        }
        let mut nt = [0u32; 3];
        for (slot, &v) in nt.iter_mut().zip(t) {
            let r = &mut remap[v as usize];
            if *r == u32::MAX {
                *r = out_pos.len() as u32;
                out_pos.push(positions[v as usize]);
            }
            *slot = *r;
        }
        out_tri.push(nt);
    }
    (out_pos, out_tri, dropped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    fn corner(c: usize) -> Vector3<f64> {
        Vector3::new((c & 1) as f64, ((c >> 1) & 1) as f64, ((c >> 2) & 1) as f64)
    }

    #[test]
    fn kuhn_split_is_positive_and_fills_the_cube() {
        let mut volume = 0.0;
        for t in &TETRAHEDRA {
            let (a, b, c, d) = (corner(t[0]), corner(t[1]), corner(t[2]), corner(t[3]));
            let det = Matrix3::from_columns(&[b - a, c - a, d - a]).determinant();
            assert!((det - 1.0).abs() < 1e-12, "tet {t:?} det {det}");
            volume += det / 6.0;
        }
        assert!((volume - 1.0).abs() < 1e-12);
    }

    #[test]
    fn even_permutations_are_even() {
        for p in EVEN_FROM {
            assert!(parity(p));
        }
        assert!(!parity([1, 0, 2, 3]));
    }

    /// A sampled sphere: closed, every edge used twice in opposite directions, volume close
    /// to 4/3 π r³, Euler characteristic 2.
    #[test]
    fn sphere_is_closed_oriented_genus_zero() {
        let h = 0.1;
        let n = 30;
        let origin = Point3::new(-1.45, -1.45, -1.45);
        let r = 1.0;
        let mut values = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let p = origin + Vector3::new(i as f64, j as f64, k as f64) * h;
                    values.push(p.coords.norm() - r);
                }
            }
        }
        let grid = DistanceGrid {
            origin,
            spacing: h,
            dims: [n, n, n],
            values,
        };
        let (pos, tri) = marching_tetrahedra(&grid);
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &tri {
            for e in 0..3 {
                *edges.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &edges {
            assert_eq!(c, 1, "directed edge ({a},{b}) used {c} times");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge ({a},{b}) has no twin");
        }
        let euler = pos.len() as i64 - (edges.len() / 2) as i64 + tri.len() as i64;
        assert_eq!(euler, 2);
        let vol: f64 = tri
            .iter()
            .map(|t| {
                let (a, b, c) = (
                    pos[t[0] as usize].coords,
                    pos[t[1] as usize].coords,
                    pos[t[2] as usize].coords,
                );
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum();
        let exact = 4.0 / 3.0 * std::f64::consts::PI;
        assert!((vol - exact).abs() / exact < 0.02, "volume {vol}");
        for p in &pos {
            assert!((p.coords.norm() - r).abs() < 0.01);
        }
    }
}
#[cfg(test)]
mod budget_tests {
    use super::super::signed_distance::{DistanceGrid, TRIANGLES_PER_CELL_AREA};

    /// Triangles per h² of surface (the hand-mesh budget's figure) against a sphere's analytic
    /// area 4πr²: measured 8.8–9.0 at 2.2 mm for r = 1–4 cm, under the budget's 12.
    #[test]
    fn triangles_per_cell_area_bounds_a_sphere() {
        let h = 0.0022;
        for r in [0.01f64, 0.02, 0.04] {
            let n = (2.0 * r / h).ceil() as usize + 5;
            let origin = nalgebra::Point3::new(-r - 2.0 * h, -r - 2.0 * h, -r - 2.0 * h);
            let mut g = DistanceGrid {
                origin,
                spacing: h,
                dims: [n, n, n],
                values: vec![0.0; n * n * n],
            };
            for i in 0..n * n * n {
                let v = g.point_of_index(i).coords.norm() - r;
                g.values[i] = if v == 0.0 { f64::MIN_POSITIVE } else { v };
            }
            let (_, t) = super::marching_tetrahedra(&g);
            let per = t.len() as f64 * h * h / (4.0 * std::f64::consts::PI * r * r);
            assert!(
                (8.0..TRIANGLES_PER_CELL_AREA).contains(&per),
                "r {r}: {per}"
            );
        }
    }
}
