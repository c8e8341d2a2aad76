//! Point containment for a triangle mesh that may not be closed or consistently wound (CAD
//! link meshes): the parity of the crossings of six axis-aligned half-rays (±x, ±y, ±z),
//! decided by vote. For a closed surface all six agree whatever the winding; a hole or a
//! missing face flips only the rays that pass through it.
//!
//! Each axis keeps the triangles binned on a grid over the two other coordinates, so one
//! query visits only the triangles whose projection covers the point's bin.

use nalgebra::Point3;
use std::collections::{BTreeSet, HashMap};

/// At least this many of the six half-rays must see odd parity for "inside". Three, not four:
/// a missing face loses crossings, so ties lean inside.
const VOTES_INSIDE: usize = 3;
/// Vertices closer than this (relative to the mesh size) are one vertex, so that a CAD soup's
/// duplicated faces are counted once.
const WELD_RELATIVE: f64 = 1e-7;
/// Crossings of one ray closer than this (relative to the mesh size) are one crossing: a CAD
/// soup often has a face twice over distinct vertices, or a surface split into coplanar
/// overlapping pieces, and each copy would flip the parity.
const SAME_CROSSING_RELATIVE: f64 = 1e-5;

#[derive(Debug, Clone)]
struct AxisBins {
    /// The ray axis (0, 1, 2); u, v are the two others.
    axis: usize,
    lo: [f64; 2],
    cell: [f64; 2],
    n: [usize; 2],
    bins: Vec<Vec<u32>>,
}

/// A prepared mesh for [`MeshInside::contains`].
#[derive(Debug, Clone)]
pub struct MeshInside {
    positions: Vec<Point3<f64>>,
    triangles: Vec<[u32; 3]>,
    axes: Vec<AxisBins>,
    /// Crossings closer than this along a ray count once (m).
    same_crossing: f64,
}

impl MeshInside {
    /// Welds coincident vertices, drops repeated and degenerate faces and bins the rest.
    pub fn new(positions: &[Point3<f64>], triangles: &[[u32; 3]]) -> MeshInside {
        let (lo, hi) = super::link_geometry::aabb_of(positions.iter())
            .unwrap_or((Point3::origin(), Point3::origin()));
        let scale = (hi - lo).norm().max(f64::MIN_POSITIVE);
        let tol = scale * WELD_RELATIVE;
        let mut welded: HashMap<[i64; 3], u32> = HashMap::new();
        let mut pos = Vec::new();
        let remap: Vec<u32> = positions
            .iter()
            .map(|p| {
                let key = [
                    (p.x / tol).round() as i64,
                    (p.y / tol).round() as i64,
                    (p.z / tol).round() as i64,
                ];
                *welded.entry(key).or_insert_with(|| {
                    pos.push(*p);
                    (pos.len() - 1) as u32
                })
            })
            .collect();
        let mut seen = BTreeSet::new();
        let mut tris = Vec::new();
        for t in triangles {
            let Some(w) = t
                .iter()
                .map(|&i| remap.get(i as usize).copied())
                .collect::<Option<Vec<u32>>>()
            else {
                continue;
            };
            if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
                continue;
            }
            let mut key = [w[0], w[1], w[2]];
            key.sort_unstable();
            if seen.insert(key) {
                tris.push([w[0], w[1], w[2]]);
            }
        }
        let axes = (0..3)
            .map(|axis| AxisBins::new(axis, &pos, &tris, lo, hi))
            .collect();
        MeshInside {
            positions: pos,
            triangles: tris,
            axes,
            same_crossing: scale * SAME_CROSSING_RELATIVE,
        }
    }

    /// True when at least three of the six half-rays from `p` cross the surface an odd number
    /// of times.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        let mut votes = 0;
        for bins in &self.axes {
            let (plus, minus) =
                bins.crossings(p, &self.positions, &self.triangles, self.same_crossing);
            votes += usize::from(plus % 2 == 1) + usize::from(minus % 2 == 1);
        }
        votes >= VOTES_INSIDE
    }
}

fn uv(axis: usize) -> (usize, usize) {
    ((axis + 1) % 3, (axis + 2) % 3)
}

impl AxisBins {
    fn new(
        axis: usize,
        pos: &[Point3<f64>],
        tris: &[[u32; 3]],
        lo: Point3<f64>,
        hi: Point3<f64>,
    ) -> AxisBins {
        let (u, v) = uv(axis);
        let side = ((tris.len() as f64).sqrt() * 0.5).ceil().clamp(1.0, 64.0) as usize;
        let n = [side, side];
        let lo2 = [lo[u], lo[v]];
        let cell = [
            ((hi[u] - lo[u]) / side as f64).max(f64::MIN_POSITIVE),
            ((hi[v] - lo[v]) / side as f64).max(f64::MIN_POSITIVE),
        ];
        let mut bins = vec![Vec::new(); side * side];
        for (ti, t) in tris.iter().enumerate() {
            let ps = t.map(|i| pos[i as usize]);
            let umin = ps.iter().map(|p| p[u]).fold(f64::INFINITY, f64::min);
            let umax = ps.iter().map(|p| p[u]).fold(f64::NEG_INFINITY, f64::max);
            let vmin = ps.iter().map(|p| p[v]).fold(f64::INFINITY, f64::min);
            let vmax = ps.iter().map(|p| p[v]).fold(f64::NEG_INFINITY, f64::max);
            let cu = |x: f64| (((x - lo2[0]) / cell[0]).floor().max(0.0) as usize).min(side - 1);
            let cv = |x: f64| (((x - lo2[1]) / cell[1]).floor().max(0.0) as usize).min(side - 1);
            for i in cu(umin)..=cu(umax) {
                for j in cv(vmin)..=cv(vmax) {
                    bins[i * side + j].push(ti as u32);
                }
            }
        }
        AxisBins {
            axis,
            lo: lo2,
            cell,
            n,
            bins,
        }
    }

    /// Distinct crossings of the line through `p` along the axis: (ahead of p, behind p).
    fn crossings(
        &self,
        p: &Point3<f64>,
        pos: &[Point3<f64>],
        tris: &[[u32; 3]],
        same: f64,
    ) -> (usize, usize) {
        let (u, v) = uv(self.axis);
        let fu = (p[u] - self.lo[0]) / self.cell[0];
        let fv = (p[v] - self.lo[1]) / self.cell[1];
        if !(fu >= 0.0 && fv >= 0.0) || fu >= self.n[0] as f64 + 1.0 || fv >= self.n[1] as f64 + 1.0
        {
            return (0, 0);
        }
        let i = (fu as usize).min(self.n[0] - 1);
        let j = (fv as usize).min(self.n[1] - 1);
        let mut heights: Vec<f64> = Vec::new();
        for &ti in &self.bins[i * self.n[1] + j] {
            let t = tris[ti as usize];
            let [a, b, c] = t.map(|k| pos[k as usize]);
            // Barycentric coordinates of p's projection in the projected triangle.
            let (au, av) = (a[u] - p[u], a[v] - p[v]);
            let (bu, bv) = (b[u] - p[u], b[v] - p[v]);
            let (cu, cv) = (c[u] - p[u], c[v] - p[v]);
            let wa = bu * cv - bv * cu;
            let wb = cu * av - cv * au;
            let wc = au * bv - av * bu;
            let inside = (wa > 0.0 && wb > 0.0 && wc > 0.0) || (wa < 0.0 && wb < 0.0 && wc < 0.0);
            if !inside {
                continue;
            }
            let sum = wa + wb + wc;
            heights.push((wa * a[self.axis] + wb * b[self.axis] + wc * c[self.axis]) / sum);
        }
        heights.sort_by(f64::total_cmp);
        let (mut plus, mut minus) = (0, 0);
        let mut last = f64::NEG_INFINITY;
        for h in heights {
            if h - last <= same {
                continue;
            }
            last = h;
            if h > p[self.axis] {
                plus += 1;
            } else {
                minus += 1;
            }
        }
        (plus, minus)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::fitting::link_geometry::{tessellate, CollisionShape};

    /// The ±1 cube as the link geometry tessellates a box (two triangles a face, face by
    /// face), every other face wound inward when `flip_some`.
    fn cube(flip_some: bool) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let (pos, mut tris) = tessellate(&CollisionShape::Cuboid {
            half_extents: [1.0; 3],
        });
        if flip_some {
            for (k, t) in tris.iter_mut().enumerate() {
                if (k / 2) % 2 == 0 {
                    t.swap(1, 2);
                }
            }
        }
        (pos, tris)
    }

    #[test]
    fn cube_inside_whatever_the_winding() {
        for flip in [false, true] {
            let (p, t) = cube(flip);
            let m = MeshInside::new(&p, &t);
            assert!(m.contains(&Point3::new(0.1, 0.23, -0.37)));
            assert!(m.contains(&Point3::new(0.93, -0.91, 0.97)));
            assert!(!m.contains(&Point3::new(1.1, 0.2, 0.3)));
            assert!(!m.contains(&Point3::new(0.3, -1.2, 0.3)));
            assert!(!m.contains(&Point3::new(3.0, 3.0, 3.0)));
        }
    }

    #[test]
    fn duplicated_and_missing_faces_are_tolerated() {
        let (p, mut t) = cube(false);
        // A duplicate face over re-indexed copies of its vertices, and one missing face.
        let base = p.len() as u32;
        let mut p2 = p.clone();
        for &k in &t[0] {
            p2.push(p[k as usize]);
        }
        t.push([base, base + 1, base + 2]);
        t.remove(3);
        let m = MeshInside::new(&p2, &t);
        assert!(m.contains(&Point3::new(0.2, 0.1, -0.3)));
        assert!(!m.contains(&Point3::new(0.2, 0.1, 1.3)));
    }
}
