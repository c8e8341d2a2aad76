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
        let count = self.points.len();
        if count == 0 || k == 0 {
            return (pts, nrm);
        }
        let total = self.length();
        if count == 1 || total <= 0.0 {
            let n = safe_normalize(self.normals[0]);
            return (vec![self.points[0]; k], vec![n; k]);
        }
        let segments = if self.closed { count } else { count - 1 };
        let mut cumulative = Vec::with_capacity(segments + 1);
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
        (pts, nrm)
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

/// Reusable buffers for contour tracing, held by the [`FastMarching`] workspace.
#[derive(Debug, Clone, Default)]
pub struct ContourScratch {
    face_seen: Vec<u32>,
    face_segment_stamp: Vec<u32>,
    face_segment: Vec<u32>,
    stamp: u32,
    faces: Vec<u32>,
    segments: Vec<Segment>,
    visited: Vec<bool>,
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

/// Traces the iso-contours at `radii` of the field of the last `fm.run`.
pub fn contour_levels(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    fm: &mut FastMarching,
    radii: &[f64],
) -> Vec<ContourLevel> {
    let (field, scratch) = fm.field_and_scratch();
    collect_faces(mesh, topo, &field, scratch);
    radii
        .iter()
        .map(|&r| trace_level(mesh, topo, &field, scratch, r))
        .collect()
}

/// Faces incident to a reached vertex, each once.
fn collect_faces(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    field: &GeodesicField<'_>,
    scratch: &mut ContourScratch,
) {
    let stamp = scratch.next_stamp(mesh.triangles.len());
    scratch.faces.clear();
    for &v in field.touched() {
        for (f, _) in topo.vertex_faces(v) {
            let seen = &mut scratch.face_seen[f as usize];
            if *seen != stamp {
                *seen = stamp;
                scratch.faces.push(f);
            }
        }
    }
}

fn trace_level(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    field: &GeodesicField<'_>,
    scratch: &mut ContourScratch,
    level: f64,
) -> ContourLevel {
    let stamp = scratch.next_stamp(mesh.triangles.len());
    scratch.segments.clear();
    for i in 0..scratch.faces.len() {
        let f = scratch.faces[i];
        let t = mesh.triangles[f as usize];
        let d = t.map(|v| field.contour_value(v));
        let inside = d.map(|x| x < level);
        let n_in = inside.iter().filter(|&&b| b).count();
        if n_in == 0 || n_in == 3 {
            continue;
        }
        let Some(start) = (0..3).find(|&i| inside[i] && !inside[(i + 1) % 3]) else {
            continue;
        };
        let Some(end) = (0..3).find(|&i| !inside[i] && inside[(i + 1) % 3]) else {
            continue;
        };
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
        let (Some((p0, n0)), Some((p1, n1))) =
            (cross(start, (start + 1) % 3), cross((end + 1) % 3, end))
        else {
            continue; // an end beyond the marched region: the contour breaks here
        };
        scratch.face_segment_stamp[f as usize] = stamp;
        scratch.face_segment[f as usize] = scratch.segments.len() as u32;
        scratch.segments.push(Segment {
            face: f,
            start_edge: start as u8,
            end_edge: end as u8,
            p0,
            n0,
            p1,
            n1,
        });
    }

    // Link segments through shared edges.
    let seg_in = |scratch: &ContourScratch, f: u32| -> Option<usize> {
        (scratch.face_segment_stamp.get(f as usize) == Some(&stamp))
            .then(|| scratch.face_segment[f as usize] as usize)
    };
    let next = |scratch: &ContourScratch, s: usize| -> Option<usize> {
        let seg = scratch.segments[s];
        let g = topo.face_neighbor(seg.face, seg.end_edge as usize)?;
        let j = seg_in(scratch, g)?;
        same_edge(mesh, &scratch.segments[j], true, &seg, false).then_some(j)
    };
    let prev = |scratch: &ContourScratch, s: usize| -> Option<usize> {
        let seg = scratch.segments[s];
        let g = topo.face_neighbor(seg.face, seg.start_edge as usize)?;
        let j = seg_in(scratch, g)?;
        same_edge(mesh, &scratch.segments[j], false, &seg, true).then_some(j)
    };

    let count = scratch.segments.len();
    scratch.visited.clear();
    scratch.visited.resize(count, false);
    let mut best: Option<(f64, ContourPolyline)> = None;
    let mut lengths: Vec<f64> = Vec::new();
    for s0 in 0..count {
        if scratch.visited[s0] {
            continue;
        }
        // Walk back to the start of an open chain (or all the way round a loop).
        let mut first = s0;
        let mut closed = false;
        while let Some(p) = prev(scratch, first) {
            if p == s0 {
                closed = true;
                break;
            }
            if scratch.visited[p] {
                break;
            }
            first = p;
            if first == s0 {
                closed = true;
                break;
            }
        }
        let mut poly = ContourPolyline {
            points: Vec::new(),
            normals: Vec::new(),
            closed,
        };
        let mut cur = first;
        loop {
            scratch.visited[cur] = true;
            let seg = scratch.segments[cur];
            poly.points.push(seg.p0);
            poly.normals.push(seg.n0);
            match next(scratch, cur) {
                Some(n) if n == first && closed => break,
                Some(n) if !scratch.visited[n] => cur = n,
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
        if best.as_ref().is_none_or(|(l, _)| len > *l) {
            best = Some((len, poly));
        }
    }
    let components = lengths.len();
    match best {
        None => ContourLevel {
            radius: level,
            polyline: None,
            complete: false,
            components,
        },
        Some((len, poly)) => {
            let significant = lengths
                .iter()
                .filter(|&&l| l >= SPLIT_SIGNIFICANCE * len)
                .count();
            ContourLevel {
                radius: level,
                complete: poly.closed && significant == 1,
                polyline: Some(poly),
                components,
            }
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

/// Resamples traced levels into [`GeodesicCircles`] of `k` points. Closed loops start where
/// they cross the ray from `centre` along `start_direction` (in the plane normal to `normal`);
/// open ones, and loops that never cross it, start at their first point. Missing levels are
/// filled as the module doc says. `None` when no level has a contour.
pub fn resample_levels(
    levels: &[ContourLevel],
    centre: &Point3<f64>,
    normal: &Vector3<f64>,
    start_direction: &Vector3<f64>,
    k: usize,
) -> Option<GeodesicCircles> {
    let mut out = GeodesicCircles {
        radii: levels.iter().map(|l| l.radius).collect(),
        points: vec![Vec::new(); levels.len()],
        normals: vec![Vec::new(); levels.len()],
        complete: levels.iter().map(|l| l.complete).collect(),
    };
    let mut have = vec![false; levels.len()];
    for (m, level) in levels.iter().enumerate() {
        if let Some(poly) = &level.polyline {
            let start = if poly.closed {
                poly.start_parameter(centre, normal, start_direction)
                    .unwrap_or(0.0)
            } else {
                0.0
            };
            let (p, n) = poly.resample(k, start);
            out.points[m] = p;
            out.normals[m] = n;
            have[m] = true;
        }
    }
    let any = have.iter().position(|&h| h)?;
    for m in 0..levels.len() {
        if have[m] {
            continue;
        }
        let src = (0..m).rev().find(|&j| have[j]).unwrap_or(any);
        out.points[m] = out.points[src].clone();
        out.normals[m] = out.normals[src].clone();
        out.complete[m] = false;
    }
    Some(out)
}

/// Runs the fast marching from `source` and returns M circles of K points at radii R·m/M,
/// started on the ray along `start_direction` (see [`resample_levels`]).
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
    fm.run(mesh, topo, source, radius);
    let radii: Vec<f64> = (1..=circles)
        .map(|m| radius * m as f64 / circles as f64)
        .collect();
    let levels = contour_levels(mesh, topo, fm, &radii);
    resample_levels(&levels, &centre, &normal, start_direction, points)
}

fn safe_normalize(n: Vector3<f64>) -> Vector3<f64> {
    let l = n.norm();
    if l > 0.0 {
        n / l
    } else {
        n
    }
}
