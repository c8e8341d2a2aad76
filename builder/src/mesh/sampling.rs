//! Uniform sampling of mesh vertices over the surface (design.md, pipeline step 4).
//!
//! Farthest-point sampling by Euclidean distance: each new sample is the vertex farthest
//! from all samples so far, so the samples cover the surface evenly whatever the vertex
//! density (dense regions of the mesh do not get more samples). The first sample is drawn
//! with probability proportional to the vertex's share of the surface area, from a
//! splitmix64 stream of `seed`; ties go to the lowest index. Cost O(n·m) with a tight,
//! branch-light inner loop (50k vertices, m = 1000: a few tens of ms).

use super::SurfaceMesh;

/// Indices of `m` vertices spread uniformly over the surface, deterministic for a `seed`.
/// When `m` is at least the vertex count, all vertices are returned in index order.
/// The first index is the seeded start; the rest follow in farthest-point order.
pub fn sample_vertices(mesh: &SurfaceMesh, m: usize, seed: u64) -> Vec<u32> {
    let n = mesh.positions.len();
    if m >= n {
        return (0..n as u32).collect();
    }
    if m == 0 {
        return Vec::new();
    }
    let start = seeded_start(mesh, seed);
    let pts: Vec<[f64; 3]> = mesh.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let mut dist = vec![f64::INFINITY; n];
    let mut out = Vec::with_capacity(m);
    let mut next = start;
    for _ in 0..m {
        out.push(next as u32);
        let c = pts[next];
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (i, (d, p)) in dist.iter_mut().zip(&pts).enumerate() {
            let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            let e = dx * dx + dy * dy + dz * dz;
            if e < *d {
                *d = e;
            }
            if *d > best.0 {
                best = (*d, i);
            }
        }
        next = best.1;
    }
    out
}

/// The start vertex: drawn with probability ∝ one third of its incident face area (uniform
/// over the surface); uniform over vertices if the mesh has no area.
fn seeded_start(mesh: &SurfaceMesh, seed: u64) -> usize {
    let n = mesh.positions.len();
    let mut weight = vec![0.0f64; n];
    for (f, t) in mesh.triangles.iter().enumerate() {
        if t.iter().all(|&v| (v as usize) < n) {
            let a = mesh.face_normal(f).norm() / 6.0;
            for &v in t {
                weight[v as usize] += a;
            }
        }
    }
    let total: f64 = weight.iter().sum();
    let u = (splitmix64(seed) >> 11) as f64 / (1u64 << 53) as f64;
    if !(total > 0.0 && total.is_finite()) {
        return ((u * n as f64) as usize).min(n - 1);
    }
    let target = u * total;
    let mut acc = 0.0;
    for (i, w) in weight.iter().enumerate() {
        acc += w;
        if acc > target {
            return i;
        }
    }
    weight.iter().rposition(|&w| w > 0.0).unwrap_or(0)
}

/// One step of splitmix64 (Steele, Lea & Flood 2014): a well-mixed 64-bit value per seed.
fn splitmix64(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
