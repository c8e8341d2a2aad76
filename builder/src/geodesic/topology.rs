//! Mesh adjacency built once per mesh and shared by every fast-marching run: vertex → faces,
//! face → faces across each edge, boundary flags, and the Kimmel–Sethian virtual vertices that
//! split obtuse corners (Kimmel & Sethian 1998, §4).

use nalgebra::{Point3, Vector2};

use crate::mesh::SurfaceMesh;

/// Marker for "no face" in [`MeshTopology::face_neighbors`].
pub const NO_FACE: u32 = u32::MAX;

/// How many triangles the obtuse-corner unfolding may cross before giving up. Kimmel and
/// Sethian note that a handful suffices on reasonable meshes; beyond that the corner keeps the
/// plain (causality-checked) update.
const MAX_UNFOLD_STEPS: usize = 24;

/// The virtual vertex of an obtuse corner: a mesh vertex reached by unfolding the triangles
/// beyond the edge opposite the corner into the corner's plane, lying inside the corner's
/// acute "causality" section. The corner is then updated from the two virtual triangles
/// (c, a, w) and (c, w, b), both acute at c.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualVertex {
    /// The mesh vertex w.
    pub vertex: u32,
    /// Its unfolded position in the corner's planar frame: c at the origin, the next vertex a of
    /// the face on the +x axis, the previous vertex b in the upper half plane.
    pub position: Vector2<f64>,
}

/// A corner's planar frame from [`MeshTopology::corner_frame`]: the corner c at the origin,
/// the next vertex a on the +x axis, the previous vertex b in the upper half plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerFrame {
    pub a: Vector2<f64>,
    pub b: Vector2<f64>,
    /// |ca|, |cb| and |ab| (m).
    pub length_a: f64,
    pub length_b: f64,
    pub length_ab: f64,
}

/// Half-edge style adjacency of a [`SurfaceMesh`].
///
/// Invariants: `vertex_face_offsets.len() == vertex_count + 1`; `face_neighbors[f][i]` is the
/// face across edge `i` of `f` (edge `i` joins corners `i` and `i+1`), or [`NO_FACE`] on a
/// boundary or non-manifold edge; `virtual_vertex[3f+i]` is set only for obtuse corners whose
/// unfolding succeeded; `virtual_users` is the inverse of `virtual_vertex`.
#[derive(Debug, Clone, Default)]
pub struct MeshTopology {
    vertex_face_offsets: Vec<u32>,
    /// Packed (face << 2 | corner) entries, grouped by vertex.
    vertex_faces: Vec<u32>,
    face_neighbors: Vec<[u32; 3]>,
    boundary_vertex: Vec<bool>,
    virtual_vertex: Vec<Option<VirtualVertex>>,
    virtual_user_offsets: Vec<u32>,
    /// Corners (3f+i) that use a vertex as their virtual vertex, grouped by that vertex.
    virtual_users: Vec<u32>,
    /// Planar frame of every corner 3f+i, as (|ca|, b.x, b.y, |cb|, |ab|) of [`corner_frame`];
    /// all zero for a degenerate corner. Precomputed so the marching's corner updates need no
    /// square roots for the frame.
    corner_frames: Vec<[f64; 5]>,
    mean_edge_length: f64,
    obtuse_corners: usize,
    unfolded_corners: usize,
}

/// Vertex `v`'s group of `items`, a list grouped by vertex with group `v` at
/// `offsets[v]..offsets[v + 1]`; empty for an out-of-range vertex.
fn grouped<'a>(offsets: &[u32], items: &'a [u32], v: u32) -> &'a [u32] {
    let v = v as usize;
    match (offsets.get(v), offsets.get(v + 1)) {
        (Some(&a), Some(&b)) => &items[a as usize..b as usize],
        _ => &[],
    }
}

impl MeshTopology {
    /// Builds the adjacency of `mesh` in O(F log F). Faces with an out-of-range index are
    /// ignored (the [`SurfaceMesh`] invariants exclude them; this only keeps us panic-free).
    pub fn new(mesh: &SurfaceMesh) -> Self {
        let nv = mesh.vertex_count();
        let faces = &mesh.triangles;
        let valid = |t: &[u32; 3]| t.iter().all(|&v| (v as usize) < nv);

        // Vertex → (face, corner), as CSR.
        let mut counts = vec![0u32; nv + 1];
        for t in faces.iter().filter(|t| valid(t)) {
            for &v in t {
                counts[v as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            counts[i + 1] += counts[i];
        }
        let vertex_face_offsets = counts.clone();
        let mut cursor = counts;
        let mut vertex_faces = vec![0u32; *vertex_face_offsets.last().unwrap_or(&0) as usize];
        for (f, t) in faces.iter().enumerate() {
            if !valid(t) {
                continue;
            }
            for (i, &v) in t.iter().enumerate() {
                let slot = &mut cursor[v as usize];
                vertex_faces[*slot as usize] = ((f as u32) << 2) | i as u32;
                *slot += 1;
            }
        }

        // Face → face across each edge, by sorting undirected edge keys.
        let mut edges: Vec<(u32, u32, u32)> = Vec::with_capacity(faces.len() * 3);
        for (f, t) in faces.iter().enumerate() {
            if !valid(t) {
                continue;
            }
            for i in 0..3 {
                let (a, b) = (t[i], t[(i + 1) % 3]);
                edges.push((a.min(b), a.max(b), ((f as u32) << 2) | i as u32));
            }
        }
        edges.sort_unstable();
        let mut face_neighbors = vec![[NO_FACE; 3]; faces.len()];
        let mut boundary_vertex = vec![false; nv];
        let mut edge_length_sum = 0.0;
        let mut edge_count = 0usize;
        let mut k = 0;
        while k < edges.len() {
            let mut j = k + 1;
            while j < edges.len() && edges[j].0 == edges[k].0 && edges[j].1 == edges[k].1 {
                j += 1;
            }
            let (a, b) = (edges[k].0, edges[k].1);
            edge_length_sum += (mesh.positions[a as usize] - mesh.positions[b as usize]).norm();
            edge_count += 1;
            if j - k == 2 {
                let (e0, e1) = (edges[k].2, edges[k + 1].2);
                face_neighbors[(e0 >> 2) as usize][(e0 & 3) as usize] = e1 >> 2;
                face_neighbors[(e1 >> 2) as usize][(e1 & 3) as usize] = e0 >> 2;
            } else {
                // Boundary (one face) or non-manifold (three or more): no neighbour.
                boundary_vertex[a as usize] = true;
                boundary_vertex[b as usize] = true;
            }
            k = j;
        }
        let mean_edge_length = if edge_count > 0 {
            edge_length_sum / edge_count as f64
        } else {
            0.0
        };

        let mut topo = MeshTopology {
            vertex_face_offsets,
            vertex_faces,
            face_neighbors,
            boundary_vertex,
            virtual_vertex: vec![None; faces.len() * 3],
            virtual_user_offsets: Vec::new(),
            virtual_users: Vec::new(),
            corner_frames: corner_frames(mesh),
            mean_edge_length,
            obtuse_corners: 0,
            unfolded_corners: 0,
        };
        topo.build_virtual_vertices(mesh);
        topo
    }

    /// Number of vertices the topology was built for.
    pub fn vertex_count(&self) -> usize {
        self.vertex_face_offsets.len().saturating_sub(1)
    }

    /// Faces incident to `v`, each as `(face, corner)` where `corner` is `v`'s index in the
    /// face. Empty for an out-of-range vertex.
    pub fn vertex_faces(&self, v: u32) -> impl Iterator<Item = (u32, usize)> + '_ {
        grouped(&self.vertex_face_offsets, &self.vertex_faces, v)
            .iter()
            .map(|&e| (e >> 2, (e & 3) as usize))
    }

    /// The face across edge `edge` (corners `edge`, `edge+1`) of face `f`, or `None` on a
    /// boundary or non-manifold edge.
    pub fn face_neighbor(&self, f: u32, edge: usize) -> Option<u32> {
        match self.face_neighbors.get(f as usize).map(|n| n[edge % 3]) {
            Some(g) if g != NO_FACE => Some(g),
            _ => None,
        }
    }

    /// True when `v` lies on a boundary or non-manifold edge.
    pub fn is_boundary_vertex(&self, v: u32) -> bool {
        self.boundary_vertex
            .get(v as usize)
            .copied()
            .unwrap_or(false)
    }

    /// The virtual vertex of corner `corner` of face `f`, if that corner is obtuse and its
    /// unfolding found a vertex inside the causality section.
    pub fn virtual_vertex(&self, f: u32, corner: usize) -> Option<&VirtualVertex> {
        self.virtual_vertex
            .get(f as usize * 3 + corner)
            .and_then(|v| v.as_ref())
    }

    /// The planar frame of corner `corner` of face `f` ([`corner_frame`] of its vertices) and
    /// the lengths |ca|, |cb|, precomputed; `None` for a degenerate corner or an out-of-range
    /// face.
    #[inline]
    pub fn corner_frame(&self, f: u32, corner: usize) -> Option<CornerFrame> {
        let &[la, x, y, lb, lab] = self.corner_frames.get(f as usize * 3 + corner)?;
        (la > 0.0 && y > 0.0).then(|| CornerFrame {
            a: Vector2::new(la, 0.0),
            b: Vector2::new(x, y),
            length_a: la,
            length_b: lb,
            length_ab: lab,
        })
    }

    /// Corners `(face, corner)` that use `w` as their virtual vertex: when `w` is frozen by the
    /// fast marching these corners must be updated too.
    pub fn virtual_users(&self, w: u32) -> impl Iterator<Item = (u32, usize)> + '_ {
        grouped(&self.virtual_user_offsets, &self.virtual_users, w)
            .iter()
            .map(|&c| (c / 3, (c % 3) as usize))
    }

    /// Mean length of the mesh's edges (m).
    pub fn mean_edge_length(&self) -> f64 {
        self.mean_edge_length
    }

    /// Number of obtuse corners, and how many of them got a virtual vertex.
    pub fn obtuse_corner_counts(&self) -> (usize, usize) {
        (self.obtuse_corners, self.unfolded_corners)
    }

    fn build_virtual_vertices(&mut self, mesh: &SurfaceMesh) {
        let nv = mesh.vertex_count();
        let mut users_count = vec![0u32; nv + 1];
        for f in 0..mesh.triangles.len() {
            let t = mesh.triangles[f];
            if t.iter().any(|&v| v as usize >= nv) {
                continue;
            }
            for corner in 0..3 {
                let c = mesh.positions[t[corner] as usize];
                let a = mesh.positions[t[(corner + 1) % 3] as usize];
                let b = mesh.positions[t[(corner + 2) % 3] as usize];
                if (a - c).dot(&(b - c)) >= 0.0 {
                    continue;
                }
                self.obtuse_corners += 1;
                if let Some(vv) = self.unfold_corner(mesh, f as u32, corner, c, a, b) {
                    self.virtual_vertex[f * 3 + corner] = Some(vv);
                    users_count[vv.vertex as usize + 1] += 1;
                    self.unfolded_corners += 1;
                }
            }
        }
        for i in 0..nv {
            users_count[i + 1] += users_count[i];
        }
        self.virtual_user_offsets = users_count.clone();
        let mut cursor = users_count;
        self.virtual_users = vec![0; *self.virtual_user_offsets.last().unwrap_or(&0) as usize];
        for (corner, vv) in self.virtual_vertex.iter().enumerate() {
            if let Some(vv) = vv {
                let slot = &mut cursor[vv.vertex as usize];
                self.virtual_users[*slot as usize] = corner as u32;
                *slot += 1;
            }
        }
    }

    /// Kimmel–Sethian §4: unfold the triangles beyond the edge opposite the obtuse corner `c`
    /// of face `f` into the face's plane until an unfolded vertex falls inside the section of
    /// directions at `c` that make at most 90° with both edges `ca` and `cb`.
    fn unfold_corner(
        &self,
        mesh: &SurfaceMesh,
        f: u32,
        corner: usize,
        c: Point3<f64>,
        a: Point3<f64>,
        b: Point3<f64>,
    ) -> Option<VirtualVertex> {
        let t = mesh.triangles[f as usize];
        let (pa, pb) = corner_frame(c, a, b)?;
        // The section: polar angles in [angle(b) − 90°, 90°] (a is at angle 0).
        let angle_b = pb.y.atan2(pb.x);
        let lo = angle_b - std::f64::consts::FRAC_PI_2;
        let hi = std::f64::consts::FRAC_PI_2;

        // The current crossing edge (p, q) with p on a's side of the section and q on b's.
        let (mut vp, mut vq) = (t[(corner + 1) % 3], t[(corner + 2) % 3]);
        let (mut pp, mut pq) = (pa, pb);
        let mut face = f;
        for _ in 0..MAX_UNFOLD_STEPS {
            let ft = mesh.triangles[face as usize];
            let edge = edge_index(&ft, vp, vq)?;
            let g = self.face_neighbor(face, edge)?;
            let gt = mesh.triangles[g as usize];
            let w = *gt.iter().find(|&&x| x != vp && x != vq)?;
            if gt.iter().any(|&x| x as usize >= mesh.vertex_count()) {
                return None;
            }
            let pw3 = mesh.positions[w as usize];
            let lp = (pw3 - mesh.positions[vp as usize]).norm();
            let lq = (pw3 - mesh.positions[vq as usize]).norm();
            let pw = unfold_point(pp, pq, lp, lq)?;
            // Polar angle in (−π/2, 3π/2]: the unfolded strip lies on the far side of ab.
            let mut angle_w = pw.y.atan2(pw.x);
            if angle_w < -std::f64::consts::FRAC_PI_2 {
                angle_w += std::f64::consts::TAU;
            }
            if angle_w >= lo && angle_w <= hi {
                return Some(VirtualVertex {
                    vertex: w,
                    position: pw,
                });
            }
            if angle_w < lo {
                // Every ray of the section leaves triangle (p, q, w) through edge (w, q).
                vp = w;
                pp = pw;
            } else {
                // … or through edge (p, w).
                vq = w;
                pq = pw;
            }
            face = g;
        }
        None
    }
}

/// The planar frame of corner `c`: `c` at the origin, `a` on the +x axis, `b` in the upper half
/// plane. `None` for a degenerate corner.
pub fn corner_frame(
    c: Point3<f64>,
    a: Point3<f64>,
    b: Point3<f64>,
) -> Option<(Vector2<f64>, Vector2<f64>)> {
    let ca = a - c;
    let cb = b - c;
    let la = ca.norm();
    if la <= 0.0 {
        return None;
    }
    let x = ca.dot(&cb) / la;
    let y = ca.cross(&cb).norm() / la;
    if y <= 0.0 {
        return None;
    }
    Some((Vector2::new(la, 0.0), Vector2::new(x, y)))
}

/// [`corner_frame`] of every corner 3f+i (zeros when degenerate or out of range).
fn corner_frames(mesh: &SurfaceMesh) -> Vec<[f64; 5]> {
    let nv = mesh.vertex_count();
    let mut out = Vec::with_capacity(mesh.triangles.len() * 3);
    for t in &mesh.triangles {
        for corner in 0..3 {
            let frame = if t.iter().all(|&v| (v as usize) < nv) {
                let c = mesh.positions[t[corner] as usize];
                let a = mesh.positions[t[(corner + 1) % 3] as usize];
                let b = mesh.positions[t[(corner + 2) % 3] as usize];
                corner_frame(c, a, b)
            } else {
                None
            };
            out.push(match frame {
                Some((pa, pb)) => [pa.x, pb.x, pb.y, pb.norm(), (pb - pa).norm()],
                None => [0.0; 5],
            });
        }
    }
    out
}

/// Local index of the edge joining `u` and `v` in triangle `t` (either direction).
fn edge_index(t: &[u32; 3], u: u32, v: u32) -> Option<usize> {
    (0..3).find(|&i| {
        let (x, y) = (t[i], t[(i + 1) % 3]);
        (x == u && y == v) || (x == v && y == u)
    })
}

/// The point at distances `lp` from `p` and `lq` from `q`, on the side of line pq away from
/// the origin (the corner being unfolded from).
fn unfold_point(p: Vector2<f64>, q: Vector2<f64>, lp: f64, lq: f64) -> Option<Vector2<f64>> {
    let e = q - p;
    let l = e.norm();
    if l <= 0.0 {
        return None;
    }
    let ex = e / l;
    let x = (lp * lp - lq * lq + l * l) / (2.0 * l);
    let h2 = lp * lp - x * x;
    if h2 < 0.0 {
        return None;
    }
    let mut nrm = Vector2::new(-ex.y, ex.x);
    if nrm.dot(&(-p)) > 0.0 {
        nrm = -nrm;
    }
    Some(p + ex * x + nrm * h2.sqrt())
}
