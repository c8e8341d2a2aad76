//! Fast Marching on triangulated domains (Kimmel & Sethian 1998), truncated at a radius.
//!
//! Vertices are FAR, TRIAL (in the narrow band, tentative distance) or ALIVE (frozen). The
//! smallest TRIAL vertex is frozen and pushes updates to the corners of its incident faces (and
//! to the obtuse corners that use it as their virtual vertex). A corner is updated from each
//! triangle with two ALIVE vertices by the planar solution of |∇T| = 1 — the virtual point
//! source at distances (T_a, T_b) from a and b, accepted only when the ray from it to the
//! corner crosses the opposite edge (upwind, hence monotone and causal) — and otherwise from
//! the edges. Obtuse corners use the two acute virtual triangles of their unfolded virtual
//! vertex ([`super::topology::VirtualVertex`]).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Vector2;

use super::topology::MeshTopology;
use crate::mesh::SurfaceMesh;

const FAR: u8 = 0;
const TRIAL: u8 = 1;
const ALIVE: u8 = 2;

/// How far past the requested radius the marching continues, in mean edge lengths, so that
/// every edge crossed by the iso-contour at the radius has both ends frozen.
const CONTOUR_MARGIN_EDGES: f64 = 2.0;

#[derive(Debug, Clone, Copy)]
struct HeapEntry {
    distance: f64,
    vertex: u32,
}

impl PartialEq for HeapEntry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for HeapEntry {}
impl PartialOrd for HeapEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for HeapEntry {
    /// Reversed, so that `BinaryHeap` pops the smallest distance.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .distance
            .total_cmp(&self.distance)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}

/// A reusable fast-marching workspace for one mesh size: distances, states, the narrow-band
/// heap and the list of touched vertices, reset in O(touched). Make one per rayon worker.
#[derive(Debug, Clone)]
pub struct FastMarching {
    distance: Vec<f64>,
    state: Vec<u8>,
    heap: BinaryHeap<HeapEntry>,
    touched: Vec<u32>,
    source: u32,
    radius: f64,
}

/// The distance field of the last [`FastMarching::run`].
#[derive(Debug, Clone, Copy)]
pub struct GeodesicField<'a> {
    distance: &'a [f64],
    state: &'a [u8],
    touched: &'a [u32],
    source: u32,
    radius: f64,
}

impl<'a> GeodesicField<'a> {
    /// Geodesic distance from the source to `v`, or `f64::INFINITY` beyond the radius (or for
    /// a vertex out of range).
    pub fn distance(&self, v: u32) -> f64 {
        match (self.state.get(v as usize), self.distance.get(v as usize)) {
            (Some(&ALIVE), Some(&d)) if d <= self.radius => d,
            _ => f64::INFINITY,
        }
    }

    /// The value used for contouring: frozen distances, also past the radius within the
    /// marching margin, and tentative distances of the narrow band; infinity elsewhere.
    pub fn contour_value(&self, v: u32) -> f64 {
        match self.state.get(v as usize) {
            Some(&FAR) | None => f64::INFINITY,
            Some(_) => self.distance[v as usize],
        }
    }

    /// Every vertex the run reached (frozen or in the narrow band).
    pub fn touched(&self) -> &'a [u32] {
        self.touched
    }

    /// The source vertex.
    pub fn source(&self) -> u32 {
        self.source
    }

    /// The truncation radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl FastMarching {
    /// A workspace for meshes of `vertex_count` vertices (it grows if a larger mesh comes).
    pub fn new(vertex_count: usize) -> Self {
        FastMarching {
            distance: vec![f64::INFINITY; vertex_count],
            state: vec![FAR; vertex_count],
            heap: BinaryHeap::new(),
            touched: Vec::new(),
            source: 0,
            radius: 0.0,
        }
    }

    /// Geodesic distances from `source`, frozen up to `radius` (plus a contouring margin of two
    /// mean edge lengths). The work is proportional to the vertices within that distance. An
    /// out-of-range source gives an empty field.
    pub fn run(
        &mut self,
        mesh: &SurfaceMesh,
        topo: &MeshTopology,
        source: u32,
        radius: f64,
    ) -> GeodesicField<'_> {
        self.march(mesh, topo, source, radius);
        self.field()
    }

    /// The field of the last run.
    pub fn field(&self) -> GeodesicField<'_> {
        GeodesicField {
            distance: &self.distance,
            state: &self.state,
            touched: &self.touched,
            source: self.source,
            radius: self.radius,
        }
    }

    fn reset(&mut self, vertex_count: usize) {
        for &v in &self.touched {
            self.distance[v as usize] = f64::INFINITY;
            self.state[v as usize] = FAR;
        }
        self.touched.clear();
        self.heap.clear();
        if self.distance.len() < vertex_count {
            self.distance.resize(vertex_count, f64::INFINITY);
            self.state.resize(vertex_count, FAR);
        }
    }

    fn march(&mut self, mesh: &SurfaceMesh, topo: &MeshTopology, source: u32, radius: f64) {
        let nv = mesh.vertex_count();
        self.reset(nv);
        self.source = source;
        self.radius = radius;
        if source as usize >= nv || topo.vertex_count() != nv || radius.is_nan() || radius < 0.0 {
            return;
        }
        let stop = radius + CONTOUR_MARGIN_EDGES * topo.mean_edge_length();
        self.distance[source as usize] = 0.0;
        self.state[source as usize] = TRIAL;
        self.touched.push(source);
        self.heap.push(HeapEntry {
            distance: 0.0,
            vertex: source,
        });
        while let Some(HeapEntry { distance, vertex }) = self.heap.pop() {
            let x = vertex as usize;
            if self.state[x] == ALIVE || distance > self.distance[x] {
                continue; // stale entry (lazy deletion)
            }
            if distance > stop {
                break;
            }
            self.state[x] = ALIVE;
            for (f, corner) in topo.vertex_faces(vertex) {
                let t = mesh.triangles[f as usize];
                for k in 1..3 {
                    let c = (corner + k) % 3;
                    if self.state[t[c] as usize] != ALIVE {
                        self.update_corner(mesh, topo, f, c);
                    }
                }
            }
            for (f, c) in topo.virtual_users(vertex) {
                let t = mesh.triangles[f as usize];
                if self.state[t[c] as usize] != ALIVE {
                    self.update_corner(mesh, topo, f, c);
                }
            }
        }
    }

    /// The tentative distance of corner `corner` of face `f` from the face's ALIVE vertices,
    /// merged into the narrow band.
    fn update_corner(&mut self, mesh: &SurfaceMesh, topo: &MeshTopology, f: u32, corner: usize) {
        let t = mesh.triangles[f as usize];
        let (vc, va, vb) = (t[corner], t[(corner + 1) % 3], t[(corner + 2) % 3]);
        let Some(frame) = topo.corner_frame(f, corner) else {
            return;
        };
        let (pa, pb) = (frame.a, frame.b);
        let da = self.alive_distance(va);
        let db = self.alive_distance(vb);
        let mut best = da + frame.length_a;
        best = best.min(db + frame.length_b);
        match topo.virtual_vertex(f, corner) {
            Some(vv) => {
                // Obtuse corner: two acute virtual triangles (c, a, w) and (c, w, b).
                let dw = self.alive_distance(vv.vertex);
                best = best.min(dw + vv.position.norm());
                if let Some(d) = planar_update(pa, da, vv.position, dw) {
                    best = best.min(d);
                }
                if let Some(d) = planar_update(vv.position, dw, pb, db) {
                    best = best.min(d);
                }
            }
            None => {
                if let Some(d) = planar_update_with_length(pa, da, pb, db, frame.length_ab) {
                    best = best.min(d);
                }
            }
        }
        let c = vc as usize;
        if best < self.distance[c] {
            if self.state[c] == FAR {
                self.state[c] = TRIAL;
                self.touched.push(vc);
            }
            self.distance[c] = best;
            self.heap.push(HeapEntry {
                distance: best,
                vertex: vc,
            });
        }
    }

    fn alive_distance(&self, v: u32) -> f64 {
        if self.state[v as usize] == ALIVE {
            self.distance[v as usize]
        } else {
            f64::INFINITY
        }
    }
}

/// The planar eikonal update of a point at the origin from two known points `pa`, `pb` with
/// distances `da`, `db` (Kimmel & Sethian 1998, eq. for the triangle update, written with the
/// virtual source): the source s with |s − a| = da, |s − b| = db on the far side of line ab;
/// accepted only if the segment from s to the origin crosses segment ab, i.e. the wavefront
/// reaches the origin through the triangle (upwind, and then the result is ≥ max(da, db)).
pub fn planar_update(pa: Vector2<f64>, da: f64, pb: Vector2<f64>, db: f64) -> Option<f64> {
    planar_update_with_length(pa, da, pb, db, (pb - pa).norm())
}

/// [`planar_update`] with |pb − pa| = `l` already known (precomputed per corner as
/// `(pb − pa).norm()`, so the result is bit-identical to [`planar_update`]'s).
#[inline]
fn planar_update_with_length(
    pa: Vector2<f64>,
    da: f64,
    pb: Vector2<f64>,
    db: f64,
    l: f64,
) -> Option<f64> {
    if !(da.is_finite() && db.is_finite()) {
        return None;
    }
    let e = pb - pa;
    // The same l² as `planar_update` computes (bit for bit), only the square root is saved.
    let l2 = e.norm_squared();
    if l2 <= 0.0 || l <= 0.0 {
        return None;
    }
    let ex = e / l;
    let x = (da * da - db * db + l2) / (2.0 * l);
    let h2 = da * da - x * x;
    if h2 < 0.0 {
        return None; // |da − db| > |ab|: no plane wave fits
    }
    let mut nrm = Vector2::new(-ex.y, ex.x);
    if nrm.dot(&pa) < 0.0 {
        // nrm must point away from the origin (the updated corner).
        nrm = -nrm;
    }
    let s = pa + ex * x + nrm * h2.sqrt();
    // Where the line from s through the origin meets line ab: a + t·e.
    let denom = s.perp(&e);
    if denom == 0.0 {
        return None;
    }
    let t = -s.perp(&pa) / denom;
    if (0.0..=1.0).contains(&t) {
        Some(s.norm())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_update_reproduces_a_plane_wave() {
        // A plane wave along +y is a point source at (nearly) infinity below the corner.
        let pa = Vector2::new(-1.0, -1.0);
        let pb = Vector2::new(1.5, -0.8);
        let src = Vector2::new(0.3, -1.0e6);
        let d = |p: Vector2<f64>| (p - src).norm();
        let got = planar_update(pa, d(pa), pb, d(pb)).unwrap();
        assert!((got - d(Vector2::zeros())).abs() < 1e-6);
    }

    #[test]
    fn planar_update_is_exact_for_a_point_source() {
        let src = Vector2::new(0.2, -3.0);
        let pa = Vector2::new(-1.0, -1.0);
        let pb = Vector2::new(1.0, -1.2);
        let got = planar_update(pa, (pa - src).norm(), pb, (pb - src).norm()).unwrap();
        assert!((got - src.norm()).abs() < 1e-12);
    }

    #[test]
    fn planar_update_rejects_a_wave_not_crossing_the_edge() {
        // Source far to the side: the ray to the origin misses segment ab.
        let src = Vector2::new(-5.0, -0.5);
        let pa = Vector2::new(-1.0, -1.0);
        let pb = Vector2::new(1.0, -1.0);
        assert!(planar_update(pa, (pa - src).norm(), pb, (pb - src).norm()).is_none());
    }
}
