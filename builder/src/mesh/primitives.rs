//! Analytic test meshes, generated (never read from disk): spheres (icosphere, optionally
//! jittered to make obtuse triangles), a closed capped cylinder, planar and height-field grids
//! (saddle, bumps) and a torus. All are welded, outward oriented, with area-weighted normals.

use std::f64::consts::{PI, TAU};

use nalgebra::{Point3, Vector3};

use super::SurfaceMesh;

/// A small deterministic generator (SplitMix64), enough for jitter and test data.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Subdivided icosahedron projected on a sphere of `radius`, at the subdivision level whose
/// vertex count (10·4^k + 2) is nearest to `target_vertices` (k ≤ 8).
pub fn icosphere(radius: f64, target_vertices: usize) -> SurfaceMesh {
    let mut level = 0u32;
    while level < 8 {
        let here = 10 * 4usize.pow(level) + 2;
        let next = 10 * 4usize.pow(level + 1) + 2;
        if target_vertices <= here
            || target_vertices.abs_diff(here) <= target_vertices.abs_diff(next)
        {
            break;
        }
        level += 1;
    }
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<Vector3<f64>> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vector3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoint = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vector3<f64>>| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let m = (positions[a as usize] + positions[b as usize]).normalize();
                positions.push(m);
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let positions = positions
        .into_iter()
        .map(|p| Point3::from(p * radius))
        .collect();
    outward(SurfaceMesh::new(positions, faces))
}

/// An icosphere whose vertices are moved tangentially by up to `jitter` × the mean edge length
/// (uniform direction, uniform magnitude) and projected back onto the sphere. A move that would
/// fold an incident triangle over (its normal turning more than ~78° from the radial direction)
/// is halved, up to four times, then dropped, so the mesh stays a valid sphere. A jitter of
/// about 0.8 makes roughly half of the triangles obtuse.
pub fn jittered_sphere(radius: f64, target_vertices: usize, jitter: f64, seed: u64) -> SurfaceMesh {
    let base = icosphere(radius, target_vertices);
    let edge = mean_edge_length(&base);
    let mut rng = SplitMix64::new(seed);
    let mut positions = base.positions.clone();
    let mut incident: Vec<Vec<usize>> = vec![Vec::new(); positions.len()];
    for (f, t) in base.triangles.iter().enumerate() {
        for &v in t {
            incident[v as usize].push(f);
        }
    }
    let well_formed = |positions: &[Point3<f64>], f: usize| {
        let [a, b, c] = base.triangles[f].map(|v| positions[v as usize]);
        let n = (b - a).cross(&(c - a));
        let radial = (a.coords + b.coords + c.coords).normalize();
        n.dot(&radial) > 0.2 * n.norm()
    };
    for v in 0..positions.len() {
        let p = positions[v];
        let n = p.coords.normalize();
        let helper = if n.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = n.cross(&helper).normalize();
        let e2 = n.cross(&e1);
        let angle = TAU * rng.next_f64();
        let mut amount = jitter * edge * rng.next_f64();
        for _ in 0..5 {
            let moved = p.coords + (e1 * angle.cos() + e2 * angle.sin()) * amount;
            positions[v] = Point3::from(moved.normalize() * radius);
            if incident[v].iter().all(|&f| well_formed(&positions, f)) {
                break;
            }
            positions[v] = p;
            amount *= 0.5;
        }
    }
    outward(SurfaceMesh::new(positions, base.triangles))
}

/// A closed cylinder about the z axis, z in [0, height]: `segments` vertices round, `rings`
/// bands along the side, and caps made of concentric rings of the same spacing.
pub fn cylinder(radius: f64, height: f64, segments: usize, rings: usize) -> SurfaceMesh {
    let segments = segments.max(3);
    let rings = rings.max(1);
    let dz = height / rings as f64;
    let cap_rings = ((radius / dz).round() as usize).max(1);
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    let ring = |positions: &mut Vec<Point3<f64>>, r: f64, z: f64| -> u32 {
        let first = positions.len() as u32;
        for s in 0..segments {
            let a = TAU * s as f64 / segments as f64;
            positions.push(Point3::new(r * a.cos(), r * a.sin(), z));
        }
        first
    };
    let band = |faces: &mut Vec<[u32; 3]>, lo: u32, hi: u32| {
        // lo ring below (or outside), hi ring above (or inside); CCW seen from outside.
        for s in 0..segments as u32 {
            let s1 = (s + 1) % segments as u32;
            faces.push([lo + s, lo + s1, hi + s1]);
            faces.push([lo + s, hi + s1, hi + s]);
        }
    };
    // Side, bottom to top.
    let side: Vec<u32> = (0..=rings)
        .map(|i| ring(&mut positions, radius, dz * i as f64))
        .collect();
    for i in 0..rings {
        band(&mut faces, side[i], side[i + 1]);
    }
    // Caps: rings shrinking to a centre vertex.
    for (z, outer, up) in [(0.0, side[0], false), (height, side[rings], true)] {
        let mut prev = outer;
        for i in (1..cap_rings).rev() {
            let r = radius * i as f64 / cap_rings as f64;
            let inner = ring(&mut positions, r, z);
            let start = faces.len();
            band(&mut faces, prev, inner);
            if !up {
                for f in &mut faces[start..] {
                    f.swap(1, 2);
                }
            }
            prev = inner;
        }
        let centre = positions.len() as u32;
        positions.push(Point3::new(0.0, 0.0, z));
        for s in 0..segments as u32 {
            let s1 = (s + 1) % segments as u32;
            if up {
                faces.push([prev + s, prev + s1, centre]);
            } else {
                faces.push([prev + s, centre, prev + s1]);
            }
        }
    }
    // The side bands go up with "lo" first, which is outward for the side; the top cap bands
    // go inward with the outer ring first, which is outward (+z) too.
    outward_checked(SurfaceMesh::new(positions, faces))
}

/// A height field z = f(x, y) over the square [−size/2, size/2]², `n` × `n` cells, each split
/// along alternating diagonals (no preferred direction). Oriented with normals towards +z.
pub fn height_field(size: f64, n: usize, f: impl Fn(f64, f64) -> f64) -> SurfaceMesh {
    let n = n.max(1);
    let h = size / n as f64;
    let mut positions = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let x = -size / 2.0 + h * i as f64;
            let y = -size / 2.0 + h * j as f64;
            positions.push(Point3::new(x, y, f(x, y)));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut faces = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            } else {
                faces.push([a, b, d]);
                faces.push([b, c, d]);
            }
        }
    }
    SurfaceMesh::new(positions, faces)
}

/// The plane z = 0 as a [`height_field`].
pub fn planar_grid(size: f64, n: usize) -> SurfaceMesh {
    height_field(size, n, |_, _| 0.0)
}

/// The symmetric saddle z = (x² − y²) / (2r): principal curvatures ±1/r at the origin.
pub fn saddle(size: f64, n: usize, r: f64) -> SurfaceMesh {
    height_field(size, n, move |x, y| (x * x - y * y) / (2.0 * r))
}

/// A torus about the z axis: tube centre radius `major`, tube radius `minor`, `nu` segments
/// round the axis and `nv` round the tube.
pub fn torus(major: f64, minor: f64, nu: usize, nv: usize) -> SurfaceMesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut positions = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = TAU * i as f64 / nu as f64;
        for j in 0..nv {
            let v = TAU * j as f64 / nv as f64;
            let r = major + minor * v.cos();
            positions.push(Point3::new(r * u.cos(), r * u.sin(), minor * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut faces = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    outward_checked(SurfaceMesh::new(positions, faces))
}

/// Mean edge length over every face edge (interior edges counted twice).
pub fn mean_edge_length(mesh: &SurfaceMesh) -> f64 {
    let mut sum = 0.0;
    for t in &mesh.triangles {
        for i in 0..3 {
            sum += (mesh.positions[t[i] as usize] - mesh.positions[t[(i + 1) % 3] as usize]).norm();
        }
    }
    sum / (3 * mesh.triangles.len()).max(1) as f64
}

/// Fraction of triangles with an angle above 90°.
pub fn obtuse_fraction(mesh: &SurfaceMesh) -> f64 {
    let obtuse = mesh
        .triangles
        .iter()
        .filter(|t| {
            (0..3).any(|i| {
                let c = mesh.positions[t[i] as usize];
                let a = mesh.positions[t[(i + 1) % 3] as usize];
                let b = mesh.positions[t[(i + 2) % 3] as usize];
                (a - c).dot(&(b - c)) < 0.0
            })
        })
        .count();
    obtuse as f64 / mesh.triangles.len().max(1) as f64
}

/// Great-circle distance between two points of a sphere of `radius` centred at the origin.
pub fn great_circle_distance(radius: f64, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let c = (a.coords.normalize().dot(&b.coords.normalize())).clamp(-1.0, 1.0);
    radius * c.acos().min(PI)
}

fn outward(mesh: SurfaceMesh) -> SurfaceMesh {
    outward_checked(mesh)
}

/// Flips every face if the (closed) mesh encloses a negative volume.
fn outward_checked(mut mesh: SurfaceMesh) -> SurfaceMesh {
    if mesh.signed_volume() < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
        mesh = SurfaceMesh::new(mesh.positions, mesh.triangles);
    }
    mesh
}
