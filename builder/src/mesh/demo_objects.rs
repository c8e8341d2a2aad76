//! Procedural demo objects, sized for the SAH hand (metres, longest side ≤ 0.30): a mug
//! with a handle (closed, genus 1), a bottle (surface of revolution) and a box with rounded
//! edges. `builder/examples/make_demo_objects.rs` writes [`demo_files`] to `data/objects/`,
//! and a test checks that regenerating gives the committed bytes.
//!
//! Every mesh goes through [`crate::mesh::cleanup::clean`], so it is welded, closed and
//! outward-oriented like any loaded file.

use nalgebra::{Point3, Vector3};

use super::cleanup::clean;
use super::io::RawMesh;
use super::ply_write::write_ply_to;
use super::SurfaceMesh;

/// Mug outer radius, height, wall and bottom thickness (m).
const MUG_R: f64 = 0.042;
const MUG_H: f64 = 0.105;
const MUG_WALL: f64 = 0.0075;
const MUG_BOTTOM: f64 = 0.009;
/// Handle: a torus in the xz-plane (ring radius, tube radius, centre x), clipped inside the wall.
const HANDLE_RING: f64 = 0.031;
const HANDLE_TUBE: f64 = 0.0068;
const HANDLE_X: f64 = MUG_R + 0.017;
/// Surface-nets grid spacing for the mug (m).
const MUG_GRID: f64 = 0.0047;

/// Rounded box half-extents and edge radius (m); grid spacing on its faces.
const BOX_HALF: [f64; 3] = [0.05, 0.035, 0.09];
const BOX_RADIUS: f64 = 0.012;
const BOX_STEP: f64 = 0.0062;

/// Bottle dimensions (m): height, body radius, neck radius, shoulder start and end heights.
const BOTTLE_H: f64 = 0.22;
const BOTTLE_R: f64 = 0.035;
const BOTTLE_NECK: f64 = 0.013;
const BOTTLE_SHOULDER: (f64, f64) = (0.14, 0.185);
const BOTTLE_SEGMENTS: usize = 44;
const BOTTLE_STEP: f64 = 0.005;

/// The demo files: name in `data/objects/` and exact bytes.
pub fn demo_files() -> Vec<(&'static str, Vec<u8>)> {
    let mut mug_ply = Vec::new();
    // Writing into a Vec cannot fail.
    let _ = write_ply_to(&mug(), &mut mug_ply);
    vec![
        ("demo_mug.ply", mug_ply),
        ("demo_bottle.off", off_bytes(&bottle())),
        ("demo_box.obj", obj_bytes(&rounded_box())),
    ]
}

/// A mug with a handle: a hollow cylinder with rounded rim and bottom, and a torus-segment
/// handle blended on; one closed genus-1 surface (surface nets on [`mug_sdf`], vertices
/// projected onto its zero set).
pub fn mug() -> SurfaceMesh {
    let lo = Point3::new(
        -MUG_R - 2.0 * MUG_GRID,
        -MUG_R - 2.0 * MUG_GRID,
        -2.0 * MUG_GRID,
    );
    let hi = Point3::new(
        HANDLE_X + HANDLE_RING + HANDLE_TUBE + 2.0 * MUG_GRID,
        MUG_R + 2.0 * MUG_GRID,
        MUG_H + 2.0 * MUG_GRID,
    );
    finish(surface_nets(&mug_sdf, lo, hi, MUG_GRID), "mug")
}

/// Signed distance-like function of the mug (negative inside, m): exact distance away from
/// the blends, smooth everywhere.
pub fn mug_sdf(p: &Point3<f64>) -> f64 {
    let rho = p.x.hypot(p.y);
    let outer = round_box_2d(rho, p.z - MUG_H / 2.0, MUG_R, MUG_H / 2.0, 0.0025);
    let cavity_h = (MUG_H - MUG_BOTTOM + 0.05) / 2.0;
    let cavity = round_box_2d(
        rho,
        p.z - MUG_BOTTOM - cavity_h,
        MUG_R - MUG_WALL,
        cavity_h,
        0.008,
    );
    let body = smax(outer, -cavity, 0.0015);
    let ring = (p.x - HANDLE_X).hypot(p.z - MUG_H / 2.0) - HANDLE_RING;
    let torus = ring.hypot(p.y) - HANDLE_TUBE;
    // Clip the part of the ring inside the mug, within the wall's thickness.
    let handle = torus.max((MUG_R - 0.5 * MUG_WALL) - p.x);
    smin(body, handle, 0.004)
}

/// A bottle: flat rounded base, cylindrical body, cosine shoulder, neck with a rounded lip;
/// a closed surface of revolution about z with rings spaced evenly along the profile.
pub fn bottle() -> SurfaceMesh {
    let profile = resample(&bottle_profile(), BOTTLE_STEP);
    let s = BOTTLE_SEGMENTS;
    let mut positions = vec![Point3::new(0.0, 0.0, 0.0)];
    let inner = profile
        .get(1..profile.len().saturating_sub(1))
        .unwrap_or(&[]);
    for &(r, z) in inner {
        for j in 0..s {
            let a = std::f64::consts::TAU * j as f64 / s as f64;
            positions.push(Point3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    positions.push(Point3::new(0.0, 0.0, BOTTLE_H));
    let rings = inner.len();
    let at = |i: usize, j: usize| (1 + i * s + j % s) as u32;
    let top = positions.len() as u32 - 1;
    let mut triangles = Vec::new();
    for j in 0..s {
        triangles.push([0, at(0, j + 1), at(0, j)]);
        triangles.push([top, at(rings - 1, j), at(rings - 1, j + 1)]);
    }
    for i in 0..rings - 1 {
        for j in 0..s {
            triangles.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    finish(
        RawMesh {
            positions,
            triangles,
            warnings: Vec::new(),
        },
        "bottle",
    )
}

/// The bottle's profile (r, z), densely sampled from the bottom pole to the top pole.
pub fn bottle_profile() -> Vec<(f64, f64)> {
    let (rb, rt) = (0.008, 0.003);
    let n = 200;
    let t = |i: usize| i as f64 / n as f64;
    let mut p = Vec::new();
    p.extend((0..n).map(|i| ((BOTTLE_R - rb) * t(i), 0.0)));
    p.extend((0..n).map(|i| {
        let a = -std::f64::consts::FRAC_PI_2 * (1.0 - t(i));
        (BOTTLE_R - rb + rb * a.cos(), rb + rb * a.sin())
    }));
    p.extend((0..n).map(|i| (BOTTLE_R, rb + (BOTTLE_SHOULDER.0 - rb) * t(i))));
    p.extend((0..n).map(|i| {
        let r = BOTTLE_NECK
            + (BOTTLE_R - BOTTLE_NECK) * (1.0 + (std::f64::consts::PI * t(i)).cos()) / 2.0;
        (
            r,
            BOTTLE_SHOULDER.0 + (BOTTLE_SHOULDER.1 - BOTTLE_SHOULDER.0) * t(i),
        )
    }));
    p.extend((0..n).map(|i| {
        (
            BOTTLE_NECK,
            BOTTLE_SHOULDER.1 + (BOTTLE_H - rt - BOTTLE_SHOULDER.1) * t(i),
        )
    }));
    p.extend((0..n).map(|i| {
        let a = std::f64::consts::FRAC_PI_2 * t(i);
        (
            BOTTLE_NECK - rt + rt * a.cos(),
            BOTTLE_H - rt + rt * a.sin(),
        )
    }));
    p.extend((0..=n).map(|i| ((BOTTLE_NECK - rt) * (1.0 - t(i)), BOTTLE_H)));
    p
}

/// A box of 0.10 × 0.07 × 0.18 m with edges rounded to 12 mm: a face grid on the outer box,
/// each point mapped to the inner box plus the radius along the way out.
pub fn rounded_box() -> SurfaceMesh {
    let axes: Vec<Vec<f64>> = BOX_HALF.iter().map(|&e| box_axis(e)).collect();
    let inner: Vector3<f64> = Vector3::from(BOX_HALF).add_scalar(-BOX_RADIUS);
    let map = |p: Vector3<f64>| -> Point3<f64> {
        let c = p.zip_map(&inner, |x, e| x.clamp(-e, e));
        Point3::from(c + (p - c).normalize() * BOX_RADIUS)
    };
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for a in 0..3 {
        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
        for sign in [-1.0, 1.0] {
            let base = positions.len() as u32;
            let (nu, nv) = (axes[u].len(), axes[v].len());
            for &cu in &axes[u] {
                for &cv in &axes[v] {
                    let mut p = Vector3::zeros();
                    p[a] = sign * BOX_HALF[a];
                    p[u] = cu;
                    p[v] = cv;
                    positions.push(map(p));
                }
            }
            let at = |i: usize, j: usize| base + (i * nv + j) as u32;
            for i in 0..nu - 1 {
                for j in 0..nv - 1 {
                    let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                    triangles.extend(split_quad(&positions, q));
                }
            }
        }
    }
    finish(
        RawMesh {
            positions,
            triangles,
            warnings: Vec::new(),
        },
        "rounded box",
    )
}

/// Grid coordinates along one box axis: evenly spaced in the two rounded bands and in the
/// flat middle, with a shared point at each band boundary.
fn box_axis(half: f64) -> Vec<f64> {
    let band = (BOX_RADIUS / BOX_STEP).ceil().max(2.0) as usize;
    let flat = (2.0 * (half - BOX_RADIUS) / BOX_STEP).ceil().max(1.0) as usize;
    let mut xs: Vec<f64> = (0..band)
        .map(|i| -half + BOX_RADIUS * i as f64 / band as f64)
        .collect();
    xs.extend(
        (0..flat)
            .map(|i| -(half - BOX_RADIUS) + 2.0 * (half - BOX_RADIUS) * i as f64 / flat as f64),
    );
    xs.extend((0..=band).map(|i| (half - BOX_RADIUS) + BOX_RADIUS * i as f64 / band as f64));
    xs
}

/// Two triangles of the quad a b c d, split along its shorter diagonal.
fn split_quad(p: &[Point3<f64>], [a, b, c, d]: [u32; 4]) -> [[u32; 3]; 2] {
    let pt = |i: u32| p[i as usize];
    if (pt(a) - pt(c)).norm_squared() <= (pt(b) - pt(d)).norm_squared() {
        [[a, b, c], [a, c, d]]
    } else {
        [[a, b, d], [b, c, d]]
    }
}

/// Naive surface nets (Gibson 1998) on a regular grid over [lo, hi]: one vertex per cell
/// the surface crosses (the mean of its edge crossings, then projected onto f = 0 by a few
/// Newton steps), one quad per crossed grid edge. Inside is f < 0.
fn surface_nets(
    f: &dyn Fn(&Point3<f64>) -> f64,
    lo: Point3<f64>,
    hi: Point3<f64>,
    h: f64,
) -> RawMesh {
    let n: [usize; 3] = [0, 1, 2].map(|a| ((hi[a] - lo[a]) / h).ceil() as usize + 1);
    let idx = |i: usize, j: usize, k: usize| (i * n[1] + j) * n[2] + k;
    let point = |i: usize, j: usize, k: usize| {
        Point3::new(
            lo.x + i as f64 * h,
            lo.y + j as f64 * h,
            lo.z + k as f64 * h,
        )
    };
    let mut value = vec![0.0; n[0] * n[1] * n[2]];
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                value[idx(i, j, k)] = f(&point(i, j, k));
            }
        }
    }
    let inside = |i: usize, j: usize, k: usize| value[idx(i, j, k)] < 0.0;

    // Cell vertices.
    let cells = [n[0] - 1, n[1] - 1, n[2] - 1];
    let cidx = |i: usize, j: usize, k: usize| (i * cells[1] + j) * cells[2] + k;
    let mut cell_vertex = vec![u32::MAX; cells[0] * cells[1] * cells[2]];
    let mut positions = Vec::new();
    const CORNERS: [[usize; 3]; 8] = [
        [0, 0, 0],
        [1, 0, 0],
        [0, 1, 0],
        [1, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [0, 1, 1],
        [1, 1, 1],
    ];
    const EDGES: [(usize, usize); 12] = [
        (0, 1),
        (2, 3),
        (4, 5),
        (6, 7),
        (0, 2),
        (1, 3),
        (4, 6),
        (5, 7),
        (0, 4),
        (1, 5),
        (2, 6),
        (3, 7),
    ];
    for i in 0..cells[0] {
        for j in 0..cells[1] {
            for k in 0..cells[2] {
                let c = CORNERS.map(|o| {
                    (
                        point(i + o[0], j + o[1], k + o[2]),
                        value[idx(i + o[0], j + o[1], k + o[2])],
                    )
                });
                let mut sum = Vector3::zeros();
                let mut count = 0;
                for (a, b) in EDGES {
                    let ((pa, fa), (pb, fb)) = (c[a], c[b]);
                    if (fa < 0.0) != (fb < 0.0) {
                        let t = fa / (fa - fb);
                        sum += pa.coords + (pb - pa) * t;
                        count += 1;
                    }
                }
                if count > 0 {
                    let start = Point3::from(sum / count as f64);
                    cell_vertex[cidx(i, j, k)] = positions.len() as u32;
                    positions.push(project(f, start, 0.5 * h));
                }
            }
        }
    }

    // One quad per crossed grid edge, around the edge, wound so its normal points from the
    // inside endpoint to the outside one.
    let mut triangles = Vec::new();
    for i in 1..n[0] - 1 {
        for j in 1..n[1] - 1 {
            for k in 1..n[2] - 1 {
                let here = inside(i, j, k);
                for axis in 0..3 {
                    let (mut a, mut b, mut c) = (i, j, k);
                    match axis {
                        0 => a += 1,
                        1 => b += 1,
                        _ => c += 1,
                    }
                    if a >= n[0] || b >= n[1] || c >= n[2] || inside(a, b, c) == here {
                        continue;
                    }
                    // The four cells around the edge from (i,j,k) along `axis`.
                    let ring: [[usize; 3]; 4] = match axis {
                        0 => [[i, j - 1, k - 1], [i, j, k - 1], [i, j, k], [i, j - 1, k]],
                        1 => [[i - 1, j, k - 1], [i - 1, j, k], [i, j, k], [i, j, k - 1]],
                        _ => [[i - 1, j - 1, k], [i, j - 1, k], [i, j, k], [i - 1, j, k]],
                    };
                    let mut q = ring.map(|[x, y, z]| cell_vertex[cidx(x, y, z)]);
                    if q.contains(&u32::MAX) {
                        continue;
                    }
                    if !here {
                        q.reverse();
                    }
                    triangles.extend(split_quad(&positions, q));
                }
            }
        }
    }
    RawMesh {
        positions,
        triangles,
        warnings: Vec::new(),
    }
}

/// Moves `p` onto f = 0 by Newton steps along the numerical gradient, at most `limit` in all.
fn project(f: &dyn Fn(&Point3<f64>) -> f64, start: Point3<f64>, limit: f64) -> Point3<f64> {
    let eps = 1e-6;
    let mut p = start;
    for _ in 0..4 {
        let v = f(&p);
        let g = Vector3::new(
            f(&(p + Vector3::x() * eps)) - f(&(p - Vector3::x() * eps)),
            f(&(p + Vector3::y() * eps)) - f(&(p - Vector3::y() * eps)),
            f(&(p + Vector3::z() * eps)) - f(&(p - Vector3::z() * eps)),
        ) / (2.0 * eps);
        let g2 = g.norm_squared();
        if g2 < 1e-12 {
            break;
        }
        let next = p - g * (v / g2);
        let moved = next - start;
        p = if moved.norm() > limit {
            start + moved.normalize() * limit
        } else {
            next
        };
    }
    p
}

/// Cleans a generated mesh; the generators are fixed, so a failure is a bug caught by tests.
fn finish(raw: RawMesh, what: &str) -> SurfaceMesh {
    match clean(raw, what) {
        Ok(m) => m.mesh,
        Err(e) => panic!("demo object generator produced an unusable mesh: {e}"),
    }
}

/// Resamples a polyline to points equally spaced by arc length, about `step` apart, keeping
/// both ends.
fn resample(poly: &[(f64, f64)], step: f64) -> Vec<(f64, f64)> {
    let mut acc = vec![0.0];
    for w in poly.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        acc.push(acc.last().copied().unwrap_or(0.0) + d);
    }
    let total = acc.last().copied().unwrap_or(0.0);
    let segments = (total / step).round().max(2.0) as usize;
    let mut out = Vec::with_capacity(segments + 1);
    let mut seg = 0;
    for s in 0..=segments {
        let target = total * s as f64 / segments as f64;
        while seg + 2 < acc.len() && acc[seg + 1] < target {
            seg += 1;
        }
        let (a, b) = (poly[seg], poly[seg + 1]);
        let len = acc[seg + 1] - acc[seg];
        let t = if len > 0.0 {
            ((target - acc[seg]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
    }
    out
}

/// Signed distance to a 2-D box of half-sizes (bx, by) with corners rounded by `r`.
fn round_box_2d(x: f64, y: f64, bx: f64, by: f64, r: f64) -> f64 {
    let (qx, qy) = (x.abs() - bx + r, y.abs() - by + r);
    qx.max(0.0).hypot(qy.max(0.0)) + qx.max(qy).min(0.0) - r
}

/// Polynomial smooth minimum (Quílez) with blend radius `k`.
fn smin(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k / 4.0
}

fn smax(a: f64, b: f64, k: f64) -> f64 {
    -smin(-a, -b, k)
}

/// A coordinate with 5 decimals (10 µm), trailing zeros trimmed, `-0` as `0`.
fn coord(x: f64) -> String {
    let s = format!("{x:.5}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" | "" => "0".to_string(),
        _ => s.to_string(),
    }
}

/// ASCII OFF bytes of `mesh`.
fn off_bytes(mesh: &SurfaceMesh) -> Vec<u8> {
    let mut s = format!(
        "OFF\n# graspdb demo object (builder/examples/make_demo_objects.rs), metres\n{} {} 0\n",
        mesh.positions.len(),
        mesh.triangles.len()
    );
    for p in &mesh.positions {
        s += &format!("{} {} {}\n", coord(p.x), coord(p.y), coord(p.z));
    }
    for t in &mesh.triangles {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    s.into_bytes()
}

/// Wavefront OBJ bytes of `mesh` (positions and triangles only).
fn obj_bytes(mesh: &SurfaceMesh) -> Vec<u8> {
    let mut s =
        String::from("# graspdb demo object (builder/examples/make_demo_objects.rs), metres\n");
    for p in &mesh.positions {
        s += &format!("v {} {} {}\n", coord(p.x), coord(p.y), coord(p.z));
    }
    for t in &mesh.triangles {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s.into_bytes()
}
