//! Clean-up of a parsed triangle soup into a [`SurfaceMesh`] (design.md, pipeline step 3).
//!
//! In order: validate (non-empty, finite, indices in range); weld coincident positions
//! exactly, then within [`WELD_TOLERANCE`] × the bounding-box diagonal; drop degenerate
//! faces (repeated index, zero area) and exact duplicates; drop unreferenced vertices;
//! orient every edge-connected patch consistently by breadth-first search over the
//! manifold face adjacency; flip closed patches whose signed volume is negative (the
//! GaTech horse is wound inwards); compute area-weighted normals.
//!
//! Non-manifold edges (more than two faces) are reported and never crossed by the
//! orientation search, so it visits each face once and cannot loop.

use std::collections::{HashMap, HashSet};

use nalgebra::{Point3, Vector3};

use super::raw::{MeshError, MeshErrorKind, RawMesh};
use super::SurfaceMesh;

/// A cleaned mesh and what the clean-up found and did.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMesh {
    /// The welded, consistently oriented mesh with area-weighted normals.
    pub mesh: SurfaceMesh,
    /// Counts and warnings from parsing and clean-up.
    pub report: MeshReport,
}

/// What clean-up found in, and did to, one input mesh.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MeshReport {
    /// Vertices as stored in the file (for STL: distinct positions as `stl_io` indexes them).
    pub input_vertices: usize,
    /// Triangles after triangulating the file's polygons.
    pub input_faces: usize,
    /// Vertices removed by welding coincident positions (exact, then within tolerance).
    pub welded_vertices: usize,
    /// Faces dropped because they repeat an index or have zero area.
    pub dropped_degenerate: usize,
    /// Faces whose winding the clean-up reversed relative to the file.
    pub flipped_faces: usize,
    /// Connected components (faces connected through shared edges).
    pub components: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Edges used by more than two faces.
    pub non_manifold_edges: usize,
    /// Every edge is shared by exactly two faces and the winding is consistent.
    pub closed: bool,
    /// Human-readable notes on anything unusual (open, non-manifold, several parts, ...).
    pub warnings: Vec<String>,
}

/// Relative weld tolerance: vertices closer than this fraction of the bounding-box diagonal
/// are merged (after exact merging). Small enough never to merge distinct vertices of a real
/// mesh, large enough to merge exporter round-off at UV seams.
pub const WELD_TOLERANCE: f64 = 1e-9;

/// A face is zero-area when |(b−a)×(c−a)| ≤ this × its longest edge², i.e. its smallest
/// angle is below ~1e-12 rad: collinear corners.
const COLLINEAR: f64 = 1e-12;

/// Largest coordinate magnitude accepted. Areas multiply two coordinates and volumes three,
/// so beyond about 1e100 they overflow to infinity, and a mesh of 1e300 coordinates was
/// refused as "all faces are degenerate". No unit a mesh file is written in comes near it.
pub const MAX_COORDINATE: f64 = 1e100;

/// Cleans `raw` (see the module docs); `origin` names the input in errors and warnings.
pub fn clean(raw: RawMesh, origin: &str) -> Result<LoadedMesh, MeshError> {
    clean_with_tolerance(raw, origin, WELD_TOLERANCE)
}

/// [`clean`] with an explicit relative weld tolerance (0 welds exact duplicates only).
pub fn clean_with_tolerance(
    raw: RawMesh,
    origin: &str,
    tolerance: f64,
) -> Result<LoadedMesh, MeshError> {
    let RawMesh {
        positions,
        triangles,
        mut warnings,
    } = raw;
    let file = || origin.to_string();
    let mut report = MeshReport {
        input_vertices: positions.len(),
        input_faces: triangles.len(),
        ..MeshReport::default()
    };
    if triangles.is_empty() {
        let reason = if positions.is_empty() {
            "no vertices and no faces"
        } else {
            "no faces"
        };
        return Err(MeshError::new(
            file(),
            MeshErrorKind::Empty {
                reason: reason.to_string(),
            },
        ));
    }
    if let Some((v, p)) = positions
        .iter()
        .enumerate()
        .find(|(_, p)| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(MeshError::new(
            file(),
            MeshErrorKind::NonFinite {
                vertex: v,
                x: p.x,
                y: p.y,
                z: p.z,
            },
        ));
    }
    if let Some((v, magnitude)) = positions
        .iter()
        .map(|p| p.coords.amax())
        .enumerate()
        .find(|&(_, m)| m > MAX_COORDINATE)
    {
        return Err(MeshError::new(
            file(),
            MeshErrorKind::HugeCoordinate {
                vertex: v,
                magnitude,
                limit: MAX_COORDINATE,
            },
        ));
    }
    let nv = positions.len();
    for (f, t) in triangles.iter().enumerate() {
        if let Some(&i) = t.iter().find(|&&i| i as usize >= nv) {
            return Err(MeshError::new(
                file(),
                MeshErrorKind::IndexOutOfRange {
                    detail: format!("face {f} refers to vertex {i}, but there are {nv} vertices"),
                },
            ));
        }
    }

    // Weld: exact, then by tolerance. `map[i]` is the welded index of input vertex i.
    let (welded, map) = weld(&positions, tolerance);
    report.welded_vertices = nv - welded.len();

    // Degenerate and duplicate faces.
    let mut faces: Vec<[u32; 3]> = Vec::with_capacity(triangles.len());
    let mut seen: HashSet<[u32; 3]> = HashSet::with_capacity(triangles.len());
    let mut duplicates = 0usize;
    for t in &triangles {
        let t = [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]];
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || zero_area(&welded, t) {
            report.dropped_degenerate += 1;
            continue;
        }
        let mut key = t;
        key.sort_unstable();
        if !seen.insert(key) {
            duplicates += 1;
            continue;
        }
        faces.push(t);
    }
    if faces.is_empty() {
        return Err(MeshError::new(
            file(),
            MeshErrorKind::AllDegenerate {
                faces: triangles.len(),
            },
        ));
    }
    if duplicates > 0 {
        warnings.push(format!("{duplicates} duplicate faces dropped"));
    }

    // Unreferenced vertices, keeping the order of the rest.
    let mut used = vec![false; welded.len()];
    for t in &faces {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut compact = vec![u32::MAX; welded.len()];
    let mut positions = Vec::with_capacity(welded.len());
    for (v, p) in welded.iter().enumerate() {
        if used[v] {
            compact[v] = positions.len() as u32;
            positions.push(*p);
        }
    }
    let unreferenced = welded.len() - positions.len();
    if unreferenced > 0 {
        warnings.push(format!("{unreferenced} unreferenced vertices dropped"));
    }
    for t in &mut faces {
        for v in t.iter_mut() {
            *v = compact[*v as usize];
        }
    }

    let topo = orient(&positions, &mut faces);
    report.flipped_faces = topo.flipped;
    report.components = topo.components;
    report.boundary_edges = topo.boundary_edges;
    report.non_manifold_edges = topo.non_manifold_edges;
    report.closed = topo.boundary_edges == 0 && topo.non_manifold_edges == 0 && topo.conflicts == 0;

    // One line per non-zero count, in this order (tests and users read them).
    let counted: [(usize, &str, &str); 7] = [
        (report.welded_vertices, "", "coincident vertices welded"),
        (report.dropped_degenerate, "", "degenerate faces dropped"),
        (
            if topo.components > 1 {
                topo.components
            } else {
                0
            },
            "",
            "separate components",
        ),
        (topo.boundary_edges, "open mesh: ", "boundary edges"),
        (
            topo.non_manifold_edges,
            "",
            "non-manifold edges (shared by more than two faces)",
        ),
        (
            topo.conflicts,
            "",
            "edges with inconsistent orientation that could not be fixed (non-orientable)",
        ),
        (
            topo.inward_patches,
            "",
            "closed components were wound inwards and have been flipped",
        ),
    ];
    for (count, prefix, what) in counted {
        if count > 0 {
            warnings.push(format!("{prefix}{count} {what}"));
        }
    }
    report.warnings = warnings;
    Ok(LoadedMesh {
        mesh: SurfaceMesh::new(positions, faces),
        report,
    })
}

/// Bytes [`clean`] may hold at once for a raw mesh of `vertices` positions and `triangles`
/// faces, for the memory budget ([`crate::budget`]), counted before it runs. Per vertex: the
/// raw position (24), the exact-weld map entry and the tolerance grid's entry with its small
/// `Vec` (hash maps reserve up to twice their length in buckets: 2 × (32 + 56) + 32), the
/// unique, kept and final positions and the normals (4 × 24) and five index or flag arrays
/// (≤ 4 each); 384 bounds the sum. Per triangle: raw, kept and final faces (3 × 12), the
/// duplicate set (2 × 16), the edge list (3 × 16), the adjacency (≈ 1.5 pairs × 2 × 8) and
/// four per-face arrays; 192 bounds the sum.
pub fn clean_bytes(vertices: usize, triangles: usize) -> u64 {
    crate::budget::bytes(vertices, 384).saturating_add(crate::budget::bytes(triangles, 192))
}

/// Bit pattern of a coordinate with −0 folded onto +0, for exact hashing.
fn key_bits(c: f64) -> u64 {
    if c == 0.0 {
        0
    } else {
        c.to_bits()
    }
}

/// Welds exactly equal positions, then (if `tolerance > 0`) positions within
/// `tolerance × diagonal` of an earlier kept one, on a hash grid of that cell size.
/// Returns the kept positions and, for each input vertex, its kept index.
fn weld(positions: &[Point3<f64>], tolerance: f64) -> (Vec<Point3<f64>>, Vec<u32>) {
    let mut exact: HashMap<[u64; 3], u32> = HashMap::with_capacity(positions.len());
    let mut unique: Vec<Point3<f64>> = Vec::with_capacity(positions.len());
    let map: Vec<u32> = positions
        .iter()
        .map(|p| {
            let key = [key_bits(p.x), key_bits(p.y), key_bits(p.z)];
            *exact.entry(key).or_insert_with(|| {
                unique.push(*p);
                (unique.len() - 1) as u32
            })
        })
        .collect();

    let diag = bbox_diagonal(&unique);
    let tol = tolerance * diag;
    if !(tol > 0.0 && tol.is_finite()) {
        return (unique, map);
    }
    let cell = |p: &Point3<f64>| -> [i64; 3] {
        [
            (p.x / tol).floor() as i64,
            (p.y / tol).floor() as i64,
            (p.z / tol).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(unique.len());
    let mut kept: Vec<Point3<f64>> = Vec::with_capacity(unique.len());
    let mut second = vec![0u32; unique.len()];
    for (u, p) in unique.iter().enumerate() {
        let c = cell(p);
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let key = [
                        c[0].saturating_add(dx),
                        c[1].saturating_add(dy),
                        c[2].saturating_add(dz),
                    ];
                    if let Some(list) = grid.get(&key) {
                        for &k in list {
                            if (kept[k as usize] - p).norm() <= tol {
                                found = Some(k);
                                break 'search;
                            }
                        }
                    }
                }
            }
        }
        second[u] = found.unwrap_or_else(|| {
            kept.push(*p);
            let k = (kept.len() - 1) as u32;
            grid.entry(c).or_default().push(k);
            k
        });
    }
    let map = map.into_iter().map(|u| second[u as usize]).collect();
    (kept, map)
}

fn bbox_diagonal(points: &[Point3<f64>]) -> f64 {
    let Some(first) = points.first() else {
        return 0.0;
    };
    let (lo, hi) = points
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
    (hi - lo).norm()
}

fn zero_area(p: &[Point3<f64>], t: [u32; 3]) -> bool {
    let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
    let (e0, e1, e2) = (b - a, c - b, a - c);
    let longest = e0
        .norm_squared()
        .max(e1.norm_squared())
        .max(e2.norm_squared());
    e0.cross(&(c - a)).norm() <= COLLINEAR * longest
}

/// What [`orient`] found.
struct Topology {
    flipped: usize,
    components: usize,
    boundary_edges: usize,
    non_manifold_edges: usize,
    conflicts: usize,
    inward_patches: usize,
}

/// Orients `faces` consistently and outward where closed, in place (see the module docs).
fn orient(positions: &[Point3<f64>], faces: &mut [[u32; 3]]) -> Topology {
    let nf = faces.len();
    // (undirected edge key, face, whether the face runs the edge from low to high index).
    let mut edges: Vec<(u64, u32, bool)> = Vec::with_capacity(3 * nf);
    for (f, t) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
            edges.push((key, f as u32, a < b));
        }
    }
    edges.sort_unstable();

    let mut boundary_edges = 0;
    let mut non_manifold_edges = 0;
    // Manifold adjacency (f, g, same direction) and union-find over all shared edges.
    let mut pairs: Vec<(u32, u32, bool)> = Vec::new();
    let mut parent: Vec<u32> = (0..nf as u32).collect();
    // Faces touching a boundary or non-manifold edge: their patch is not closed.
    let mut open_face = vec![false; nf];
    for group in edges.chunk_by(|a, b| a.0 == b.0) {
        match group {
            [_] => {
                boundary_edges += 1;
                open_face[group[0].1 as usize] = true;
            }
            [a, b] => pairs.push((a.1, b.1, a.2 == b.2)),
            _ => {
                non_manifold_edges += 1;
                for e in group {
                    open_face[e.1 as usize] = true;
                }
            }
        }
        if let Some((first, rest)) = group.split_first() {
            for e in rest {
                union(&mut parent, first.1, e.1);
            }
        }
    }
    let components = (0..nf as u32)
        .filter(|&f| find(&mut parent, f) == f)
        .count();

    // CSR adjacency over manifold edges.
    let mut start = vec![0u32; nf + 1];
    for &(f, g, _) in &pairs {
        start[f as usize + 1] += 1;
        start[g as usize + 1] += 1;
    }
    for i in 0..nf {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut adj = vec![(0u32, false); 2 * pairs.len()];
    for &(f, g, same) in &pairs {
        adj[fill[f as usize] as usize] = (g, same);
        fill[f as usize] += 1;
        adj[fill[g as usize] as usize] = (f, same);
        fill[g as usize] += 1;
    }

    let centre = {
        let (lo, hi) = positions
            .iter()
            .fold((positions[0], positions[0]), |(lo, hi), p| {
                (lo.inf(p), hi.sup(p))
            });
        nalgebra::center(&lo, &hi)
    };
    let mut flip = vec![false; nf];
    let mut visited = vec![false; nf];
    let mut queue: Vec<u32> = Vec::new();
    let mut patch: Vec<u32> = Vec::new();
    let mut conflict_edges = 0usize;
    let mut inward_patches = 0usize;
    for seed in 0..nf {
        if visited[seed] {
            continue;
        }
        visited[seed] = true;
        patch.clear();
        queue.clear();
        queue.push(seed as u32);
        let mut head = 0;
        while let Some(&f) = queue.get(head) {
            head += 1;
            patch.push(f);
            let (lo, hi) = (start[f as usize] as usize, start[f as usize + 1] as usize);
            for &(g, same) in &adj[lo..hi] {
                // Two faces agree when they run their shared edge in opposite directions.
                let want = flip[f as usize] ^ same;
                if !visited[g as usize] {
                    visited[g as usize] = true;
                    flip[g as usize] = want;
                    queue.push(g);
                } else if flip[g as usize] != want {
                    conflict_edges += 1;
                }
            }
        }
        let closed = patch.iter().all(|&f| !open_face[f as usize]);
        let reverse = if closed {
            let volume: f64 = patch
                .iter()
                .map(|&f| oriented_volume(positions, faces[f as usize], flip[f as usize], &centre))
                .sum();
            let reverse = volume < 0.0;
            inward_patches += usize::from(reverse);
            reverse
        } else {
            // Open: keep the winding most of the file's faces already had.
            let flipped = patch.iter().filter(|&&f| flip[f as usize]).count();
            2 * flipped > patch.len()
        };
        if reverse {
            for &f in &patch {
                flip[f as usize] = !flip[f as usize];
            }
        }
    }
    let mut flipped = 0;
    for (t, &fl) in faces.iter_mut().zip(&flip) {
        if fl {
            t.swap(1, 2);
            flipped += 1;
        }
    }
    Topology {
        flipped,
        components,
        boundary_edges,
        non_manifold_edges,
        // Each inconsistent edge is seen from both of its faces.
        conflicts: conflict_edges / 2,
        inward_patches,
    }
}

fn oriented_volume(p: &[Point3<f64>], t: [u32; 3], flip: bool, c: &Point3<f64>) -> f64 {
    let a: Vector3<f64> = p[t[0] as usize] - c;
    let b: Vector3<f64> = p[t[1] as usize] - c;
    let d: Vector3<f64> = p[t[2] as usize] - c;
    let v = a.dot(&b.cross(&d)) / 6.0;
    if flip {
        -v
    } else {
        v
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let up = parent[parent[x as usize] as usize];
        parent[x as usize] = up;
        x = up;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    }
}
