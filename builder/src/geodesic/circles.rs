//! Geodesic circles (paper §IV-A): iso-contours of a fast-marching field, traced through the
//! faces into polylines and resampled to K points equally spaced by arc length.
//!
//! Behaviour at the awkward places, which ARCHITECTURE.md documents:
//! - A face's contour piece is oriented with the inside (d < r) on its left seen from outside
//!   (the face's orientation), so a loop around the source runs counter-clockwise about the
//!   outward normal.
//! - The geodesic ball {d < r} is connected, but its boundary may have several components (a
//!   contour that splits: the ball wrapped around a handle, or swallowed a hole, or a small
//!   island of larger distance behind a bump). We keep the **longest** component — the one that
//!   encloses the source and the most of the ball; on a handle both sides of the ball boundary
//!   are long and the longer is the outer one. The circle is marked incomplete when another
//!   component longer than [`SPLIT_SIGNIFICANCE`] of the kept one exists.
//! - A contour that reaches a mesh boundary is an open polyline: it is still resampled (K
//!   points from its start to its end, endpoints included) and marked incomplete.
//! - A radius with no contour at all (nothing reached it): the circle is filled with the points
//!   and normals of the nearest smaller circle that has a contour (or the nearest larger one if
//!   none is smaller) and marked incomplete.

use nalgebra::{Point3, Vector3};

use super::fast_marching::{FastMarching, GeodesicField};
use super::topology::MeshTopology;
use crate::mesh::SurfaceMesh;

/// A second contour component at least this fraction of the kept one's length makes the
/// circle incomplete (a split); shorter ones are islands and are ignored.
pub const SPLIT_SIGNIFICANCE: f64 = 0.05;

/// M geodesic circles of K points each around one source vertex.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GeodesicCircles {
    /// r_m = R·m/M, m = 1..M (m).
    pub radii: Vec<f64>,
    /// K points per circle, counter-clockwise about the centre normal.
    pub points: Vec<Vec<Point3<f64>>>,
    /// Unit normals interpolated from the vertex normals at those points.
    pub normals: Vec<Vec<Vector3<f64>>>,
    /// True when the circle is one closed loop (see the module doc).
    pub complete: Vec<bool>,
}

/// One traced contour component.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContourPolyline {
    pub points: Vec<Point3<f64>>,
    /// Interpolated (unnormalised) vertex normals at the points.
    pub normals: Vec<Vector3<f64>>,
    /// The last point joins the first.
    pub closed: bool,
}

impl ContourPolyline {
    /// Arc length, including the closing segment of a closed loop.
    pub fn length(&self) -> f64 {
        let open: f64 = self.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        match (self.closed, self.points.first(), self.points.last()) {
            (true, Some(a), Some(b)) => open + (a - b).norm(),
            _ => open,
        }
    }

    /// Reverses the traversal direction.
    pub fn reverse(&mut self) {
        self.points.reverse();
        self.normals.reverse();
    }

    /// Arc length at which the loop crosses the ray from `centre` along `u` in the plane normal
    /// to `n`, going from negative to non-negative polar angle (about `n`). `None` when it never
    /// does (an open arc that stops short, or a degenerate loop).
    pub fn start_parameter(
        &self,
        centre: &Point3<f64>,
        n: &Vector3<f64>,
        u: &Vector3<f64>,
    ) -> Option<f64> {
        let v = n.cross(u);
        let count = self.points.len();
        let segments = if self.closed {
            count
        } else {
            count.saturating_sub(1)
        };
        let mut s = 0.0;
        for i in 0..segments {
            let p = self.points[i];
            let q = self.points[(i + 1) % count];
            let len = (q - p).norm();
            let (vp, vq) = ((p - centre).dot(&v), (q - centre).dot(&v));
            if vp < 0.0 && vq >= 0.0 {
                let t = -vp / (vq - vp);
                let x = p + (q - p) * t;
                if (x - centre).dot(u) > 0.0 {
                    return Some(s + t * len);
                }
            }
            s += len;
        }
        None
    }

    /// `k` points equally spaced by arc length, with normalised interpolated normals. A closed
    /// loop starts at arc length `start` (taken modulo the length) and spaces its points by
    /// L/k; an open one runs from its first point to its last, spaced by L/(k−1).
    pub fn resample(&self, k: usize, start: f64) -> (Vec<Point3<f64>>, Vec<Vector3<f64>>) {
        let mut pts = Vec::with_capacity(k);
        let mut nrm = Vec::with_capacity(k);
        self.resample_into(k, start, &mut pts, &mut nrm, &mut Vec::new());
        (pts, nrm)
    }

    /// [`Self::resample`], appending to `pts` and `nrm` (`cumulative` is a scratch buffer), so
    /// that a caller can reuse its buffers.
    pub fn resample_into(
        &self,
        k: usize,
        start: f64,
        pts: &mut Vec<Point3<f64>>,
        nrm: &mut Vec<Vector3<f64>>,
        cumulative: &mut Vec<f64>,
    ) {
        let count = self.points.len();
        if count == 0 || k == 0 {
            return;
        }
        let total = self.length();
        if count == 1 || total <= 0.0 {
            let n = safe_normalize(self.normals[0]);
            pts.extend(std::iter::repeat_n(self.points[0], k));
            nrm.extend(std::iter::repeat_n(n, k));
            return;
        }
        let segments = if self.closed { count } else { count - 1 };
        cumulative.clear();
        cumulative.push(0.0);
        for i in 0..segments {
            let len = (self.points[(i + 1) % count] - self.points[i]).norm();
            cumulative.push(cumulative[i] + len);
        }
        let (step, offset) = if self.closed {
            (total / k as f64, start.rem_euclid(total))
        } else {
            (total / (k.max(2) - 1) as f64, 0.0)
        };
        for i in 0..k {
            let target = if self.closed {
                (offset + step * i as f64).rem_euclid(total)
            } else {
                (step * i as f64).min(total)
            };
            let j = cumulative
                .partition_point(|&c| c <= target)
                .saturating_sub(1)
                .min(segments - 1);
            let len = cumulative[j + 1] - cumulative[j];
            let t = if len > 0.0 {
                ((target - cumulative[j]) / len).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (a, b) = (j, (j + 1) % count);
            pts.push(self.points[a] + (self.points[b] - self.points[a]) * t);
            nrm.push(safe_normalize(
                self.normals[a] + (self.normals[b] - self.normals[a]) * t,
            ));
        }
    }
}

/// The contour of one level: the kept component and whether the circle is complete.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContourLevel {
    pub radius: f64,
    pub polyline: Option<ContourPolyline>,
    pub complete: bool,
    /// Number of components found (islands included).
    pub components: usize,
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    face: u32,
    start_edge: u8,
    end_edge: u8,
    p0: Point3<f64>,
    n0: Vector3<f64>,
    p1: Point3<f64>,
    n1: Vector3<f64>,
}

/// Reusable buffers for contour tracing; keep one per worker beside its [`FastMarching`].
#[derive(Debug, Clone, Default)]
pub struct ContourScratch {
    face_seen: Vec<u32>,
    face_segment_stamp: Vec<u32>,
    face_segment: Vec<u32>,
    stamp: u32,
    /// Segments of every level, in face order, from the one pass over the reached faces.
    level_segments: Vec<Vec<Segment>>,
    visited: Vec<bool>,
    lengths: Vec<f64>,
    /// The component being traced (swapped with the kept one when longer).
    candidate: ContourPolyline,
}

impl ContourScratch {
    fn next_stamp(&mut self, face_count: usize) -> u32 {
        if self.face_seen.len() < face_count {
            self.face_seen.resize(face_count, 0);
            self.face_segment_stamp.resize(face_count, 0);
            self.face_segment.resize(face_count, 0);
        }
        if self.stamp == u32::MAX {
            self.face_seen.iter_mut().for_each(|s| *s = 0);
            self.face_segment_stamp.iter_mut().for_each(|s| *s = 0);
            self.stamp = 0;
        }
        self.stamp += 1;
        self.stamp
    }
}

/// Traces the iso-contours at `radii` of a fast-marching field.
pub fn contour_levels(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    field: &GeodesicField<'_>,
    radii: &[f64],
) -> Vec<ContourLevel> {
    let mut out = Vec::new();
    let mut scratch = ContourScratch::default();
    contour_levels_into(mesh, topo, field, radii, &mut scratch, &mut out);
    out
}

/// [`contour_levels`] into `out`, reusing the polylines already there (no allocation once the
/// buffers have grown). One pass over the faces of the reached vertices finds the segments of
/// every level; each level's segments are then chained.
pub fn contour_levels_into(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    field: &GeodesicField<'_>,
    radii: &[f64],
    scratch: &mut ContourScratch,
    out: &mut Vec<ContourLevel>,
) {
    collect_segments(mesh, topo, field, scratch, radii);
    out.truncate(radii.len());
    out.resize_with(radii.len(), ContourLevel::default);
    for (m, (&r, level)) in radii.iter().zip(out.iter_mut()).enumerate() {
        link_level(mesh, topo, scratch, m, r, level);
    }
}

/// Every face incident to a reached vertex, once, cut by every level it straddles: one
/// segment per (face, level), oriented with d < r on its left, in `level_segments[m]`.
fn collect_segments(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    field: &GeodesicField<'_>,
    scratch: &mut ContourScratch,
    radii: &[f64],
) {
    let stamp = scratch.next_stamp(mesh.triangles.len());
    scratch.level_segments.truncate(radii.len());
    scratch
        .level_segments
        .resize_with(radii.len(), Default::default);
    scratch.level_segments.iter_mut().for_each(|l| l.clear());
    for &v in field.touched() {
        for (f, _) in topo.vertex_faces(v) {
            let seen = &mut scratch.face_seen[f as usize];
            if *seen == stamp {
                continue;
            }
            *seen = stamp;
            let t = mesh.triangles[f as usize];
            let d = t.map(|v| field.contour_value(v));
            let lo = d[0].min(d[1]).min(d[2]);
            let hi = d[0].max(d[1]).max(d[2]);
            for (m, &level) in radii.iter().enumerate() {
                // Straddled: some d < level and some d ≥ level.
                if !(lo < level && level <= hi) {
                    continue;
                }
                if let Some(seg) = face_segment(mesh, f, &t, &d, level) {
                    scratch.level_segments[m].push(seg);
                }
            }
        }
    }
}

/// The piece of the iso-contour at `level` in face `f` (vertices `t`, values `d`), which
/// straddles it; `None` when an end lies beyond the marched region (the contour breaks here).
fn face_segment(
    mesh: &SurfaceMesh,
    f: u32,
    t: &[u32; 3],
    d: &[f64; 3],
    level: f64,
) -> Option<Segment> {
    let inside = d.map(|x| x < level);
    let start = (0..3).find(|&i| inside[i] && !inside[(i + 1) % 3])?;
    let end = (0..3).find(|&i| !inside[i] && inside[(i + 1) % 3])?;
    let cross = |inner: usize, outer: usize| -> Option<(Point3<f64>, Vector3<f64>)> {
        let (di, dout) = (d[inner], d[outer]);
        if !dout.is_finite() || dout <= di {
            return None;
        }
        let s = ((level - di) / (dout - di)).clamp(0.0, 1.0);
        let (vi, vo) = (t[inner] as usize, t[outer] as usize);
        let p = mesh.positions[vi] + (mesh.positions[vo] - mesh.positions[vi]) * s;
        let n = mesh.normals[vi] + (mesh.normals[vo] - mesh.normals[vi]) * s;
        Some((p, n))
    };
    let (p0, n0) = cross(start, (start + 1) % 3)?;
    let (p1, n1) = cross((end + 1) % 3, end)?;
    Some(Segment {
        face: f,
        start_edge: start as u8,
        end_edge: end as u8,
        p0,
        n0,
        p1,
        n1,
    })
}

/// Chains the segments of level `m` through shared edges into components and keeps the
/// longest in `out` (see the module doc).
fn link_level(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    scratch: &mut ContourScratch,
    m: usize,
    level: f64,
    out: &mut ContourLevel,
) {
    let stamp = scratch.next_stamp(mesh.triangles.len());
    let ContourScratch {
        face_segment_stamp,
        face_segment,
        level_segments,
        visited,
        lengths,
        candidate,
        ..
    } = scratch;
    let segments: &[Segment] = &level_segments[m];
    for (i, seg) in segments.iter().enumerate() {
        face_segment_stamp[seg.face as usize] = stamp;
        face_segment[seg.face as usize] = i as u32;
    }
    let seg_in = |f: u32| -> Option<usize> {
        (face_segment_stamp.get(f as usize) == Some(&stamp))
            .then(|| face_segment[f as usize] as usize)
    };
    let next = |s: usize| -> Option<usize> {
        let seg = segments[s];
        let g = topo.face_neighbor(seg.face, seg.end_edge as usize)?;
        let j = seg_in(g)?;
        same_edge(mesh, &segments[j], true, &seg, false).then_some(j)
    };
    let prev = |s: usize| -> Option<usize> {
        let seg = segments[s];
        let g = topo.face_neighbor(seg.face, seg.start_edge as usize)?;
        let j = seg_in(g)?;
        same_edge(mesh, &segments[j], false, &seg, true).then_some(j)
    };

    let count = segments.len();
    visited.clear();
    visited.resize(count, false);
    lengths.clear();
    let mut best = out.polyline.take().unwrap_or_default();
    let mut best_len: Option<f64> = None;
    for s0 in 0..count {
        if visited[s0] {
            continue;
        }
        // Walk back to the start of an open chain (or all the way round a loop).
        let mut first = s0;
        let mut closed = false;
        while let Some(p) = prev(first) {
            if p == s0 {
                closed = true;
                break;
            }
            if visited[p] {
                break;
            }
            first = p;
            if first == s0 {
                closed = true;
                break;
            }
        }
        let poly = &mut *candidate;
        poly.points.clear();
        poly.normals.clear();
        poly.closed = closed;
        let mut cur = first;
        loop {
            visited[cur] = true;
            let seg = segments[cur];
            poly.points.push(seg.p0);
            poly.normals.push(seg.n0);
            match next(cur) {
                Some(n) if n == first && closed => break,
                Some(n) if !visited[n] => cur = n,
                _ => {
                    poly.points.push(seg.p1);
                    poly.normals.push(seg.n1);
                    poly.closed = false;
                    break;
                }
            }
        }
        let len = poly.length();
        lengths.push(len);
        if best_len.is_none_or(|l| len > l) {
            std::mem::swap(poly, &mut best);
            best_len = Some(len);
        }
    }
    out.radius = level;
    out.components = lengths.len();
    match best_len {
        None => {
            out.complete = false;
            // Keep the buffers for the next patch, but report no contour.
            *candidate = best;
            out.polyline = None;
        }
        Some(len) => {
            let significant = lengths
                .iter()
                .filter(|&&l| l >= SPLIT_SIGNIFICANCE * len)
                .count();
            out.complete = best.closed && significant == 1;
            out.polyline = Some(best);
        }
    }
}

/// True when `a`'s start (or end) edge and `b`'s start (or end) edge are the same mesh edge.
fn same_edge(mesh: &SurfaceMesh, a: &Segment, a_start: bool, b: &Segment, b_start: bool) -> bool {
    let key = |s: &Segment, start: bool| {
        let t = mesh.triangles[s.face as usize];
        let e = if start { s.start_edge } else { s.end_edge } as usize;
        let (x, y) = (t[e], t[(e + 1) % 3]);
        (x.min(y), x.max(y))
    };
    key(a, a_start) == key(b, b_start)
}

/// M resampled circles of K points stored flat (circle m is `points[m·K..(m+1)·K]`), the
/// reusable buffer [`resample_levels_flat`] fills.
#[derive(Debug, Clone, Default)]
pub struct FlatCircles {
    pub points: Vec<Point3<f64>>,
    pub normals: Vec<Vector3<f64>>,
    pub complete: Vec<bool>,
    /// K.
    pub k: usize,
    have: Vec<bool>,
    cumulative: Vec<f64>,
}

impl FlatCircles {
    /// Circle `m`'s points.
    pub fn circle(&self, m: usize) -> &[Point3<f64>] {
        self.points.get(m * self.k..(m + 1) * self.k).unwrap_or(&[])
    }

    /// The circles as [`GeodesicCircles`] (radii from `levels`).
    pub fn to_circles(&self, levels: &[ContourLevel]) -> GeodesicCircles {
        let k = self.k.max(1);
        GeodesicCircles {
            radii: levels.iter().map(|l| l.radius).collect(),
            points: self.points.chunks(k).map(<[_]>::to_vec).collect(),
            normals: self.normals.chunks(k).map(<[_]>::to_vec).collect(),
            complete: self.complete.clone(),
        }
    }
}

/// Resamples traced levels into circles of `k` points, in a reusable [`FlatCircles`]. Closed
/// loops start where they cross the ray from `centre` along `start_direction` (in the plane
/// normal to `normal`); open ones, and loops that never cross it, start at their first point.
/// Missing levels are filled as the module doc says. False when no level has a contour.
pub fn resample_levels_flat(
    levels: &[ContourLevel],
    centre: &Point3<f64>,
    normal: &Vector3<f64>,
    start_direction: &Vector3<f64>,
    k: usize,
    out: &mut FlatCircles,
) -> bool {
    let m_count = levels.len();
    out.k = k;
    out.points.clear();
    out.normals.clear();
    out.complete.clear();
    out.complete.extend(levels.iter().map(|l| l.complete));
    out.have.clear();
    out.have.resize(m_count, false);
    let origin = Point3::origin();
    let zero = Vector3::zeros();
    for (m, level) in levels.iter().enumerate() {
        let at = out.points.len();
        if let Some(poly) = &level.polyline {
            let start = if poly.closed {
                poly.start_parameter(centre, normal, start_direction)
                    .unwrap_or(0.0)
            } else {
                0.0
            };
            poly.resample_into(
                k,
                start,
                &mut out.points,
                &mut out.normals,
                &mut out.cumulative,
            );
        }
        // A polyline with no points gives nothing: that level is missing, filled below.
        out.have[m] = out.points.len() == at + k && out.normals.len() == at + k;
        if !out.have[m] {
            out.points.truncate(at);
            out.normals.truncate(at);
            out.points.resize(at + k, origin);
            out.normals.resize(at + k, zero);
        }
    }
    let Some(any) = out.have.iter().position(|&h| h) else {
        return false;
    };
    for m in 0..m_count {
        if out.have[m] {
            continue;
        }
        let src = (0..m).rev().find(|&j| out.have[j]).unwrap_or(any);
        out.points.copy_within(src * k..(src + 1) * k, m * k);
        out.normals.copy_within(src * k..(src + 1) * k, m * k);
        out.complete[m] = false;
    }
    true
}

/// Runs the fast marching from `source` and returns M circles of K points at radii R·m/M,
/// started on the ray along `start_direction` (see [`resample_levels_flat`]).
#[allow(clippy::too_many_arguments)]
pub fn geodesic_circles(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    fm: &mut FastMarching,
    source: u32,
    radius: f64,
    circles: usize,
    points: usize,
    start_direction: &Vector3<f64>,
) -> Option<GeodesicCircles> {
    let centre = *mesh.positions.get(source as usize)?;
    let normal = *mesh.normals.get(source as usize)?;
    let field = fm.run(mesh, topo, source, radius);
    let radii: Vec<f64> = (1..=circles)
        .map(|m| radius * m as f64 / circles as f64)
        .collect();
    let levels = contour_levels(mesh, topo, &field, &radii);
    let mut flat = FlatCircles::default();
    resample_levels_flat(
        &levels,
        &centre,
        &normal,
        start_direction,
        points,
        &mut flat,
    )
    .then(|| flat.to_circles(&levels))
}

fn safe_normalize(n: Vector3<f64>) -> Vector3<f64> {
    let l = n.norm();
    if l > 0.0 {
        n / l
    } else {
        n
    }
}
