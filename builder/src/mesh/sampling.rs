//! Uniform sampling of mesh vertices over the surface (design.md, pipeline step 4).
//!
//! Farthest-point sampling by Euclidean distance: each new sample is the vertex farthest
//! from all samples so far, so the samples cover the surface evenly whatever the vertex
//! density (dense regions of the mesh do not get more samples). The first sample is drawn
//! with probability proportional to the vertex's share of the surface area, from a
//! splitmix64 stream of `seed`; ties go to the lowest index. Worst case O(n·m), but vertices
//! are kept in spatial blocks and a new sample skips every block it cannot bring closer, so
//! later samples touch only their neighbourhood.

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
    let mut blocks = Blocks::new(mesh);
    let mut out = Vec::with_capacity(m);
    let mut next = seeded_start(mesh, seed) as u32;
    for _ in 0..m {
        out.push(next);
        next = blocks.add_sample(mesh.positions[next as usize].coords.into());
    }
    out
}

/// Vertices grouped into spatially coherent blocks of [`BLOCK`] points with a bounding box
/// and the block's largest distance-to-samples, so that a new sample only visits blocks it
/// can bring closer: a block whose box is at least its current maximum away is skipped.
/// Exactly the plain farthest-point result (same argmax, ties → lowest index).
struct Blocks {
    /// Original vertex index of each sorted slot.
    index: Vec<u32>,
    pts: Vec<[f64; 3]>,
    /// Squared distance of each slot to the nearest sample so far.
    dist: Vec<f64>,
    blocks: Vec<Block>,
}

struct Block {
    lo: [f64; 3],
    hi: [f64; 3],
    range: std::ops::Range<usize>,
    /// Largest `dist` in the block and the lowest original index attaining it.
    max: (f64, u32),
}

const BLOCK: usize = 64;

impl Blocks {
    fn new(mesh: &SurfaceMesh) -> Blocks {
        let n = mesh.positions.len();
        let (lo, hi) = mesh
            .bounding_box()
            .map(|(lo, hi)| (lo.coords, hi.coords))
            .unwrap_or_default();
        let k = ((n as f64 / BLOCK as f64).cbrt().ceil() as usize).max(1);
        let extent = (hi - lo).map(|e| if e > 0.0 { e } else { 1.0 });
        let cell = |p: &nalgebra::Point3<f64>| -> usize {
            let c = |a: usize| (((p[a] - lo[a]) / extent[a] * k as f64) as usize).min(k - 1);
            // Serpentine order keeps consecutive cells adjacent.
            let (x, mut y, mut z) = (c(0), c(1), c(2));
            if x % 2 == 1 {
                y = k - 1 - y;
            }
            if (x * k + y) % 2 == 1 {
                z = k - 1 - z;
            }
            (x * k + y) * k + z
        };
        let mut index: Vec<u32> = (0..n as u32).collect();
        index.sort_by_key(|&i| (cell(&mesh.positions[i as usize]), i));
        let pts: Vec<[f64; 3]> = index
            .iter()
            .map(|&i| mesh.positions[i as usize].coords.into())
            .collect();
        let blocks = (0..n.div_ceil(BLOCK))
            .map(|b| {
                let range = b * BLOCK..((b + 1) * BLOCK).min(n);
                let mut lo = [f64::INFINITY; 3];
                let mut hi = [f64::NEG_INFINITY; 3];
                for p in &pts[range.clone()] {
                    for a in 0..3 {
                        lo[a] = lo[a].min(p[a]);
                        hi[a] = hi[a].max(p[a]);
                    }
                }
                Block {
                    lo,
                    hi,
                    range,
                    max: (f64::INFINITY, 0),
                }
            })
            .collect();
        Blocks {
            index,
            pts,
            dist: vec![f64::INFINITY; n],
            blocks,
        }
    }

    /// Takes `c` as a new sample and returns the (original) index of the vertex now
    /// farthest from all samples.
    fn add_sample(&mut self, c: [f64; 3]) -> u32 {
        for b in &mut self.blocks {
            let gap: f64 = (0..3)
                .map(|a| {
                    let d = (b.lo[a] - c[a]).max(c[a] - b.hi[a]).max(0.0);
                    d * d
                })
                .sum();
            if gap >= b.max.0 {
                continue;
            }
            let mut max = (f64::NEG_INFINITY, u32::MAX);
            let range = b.range.clone();
            for ((d, p), &i) in self.dist[range.clone()]
                .iter_mut()
                .zip(&self.pts[range.clone()])
                .zip(&self.index[range])
            {
                let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
                let e = dx * dx + dy * dy + dz * dz;
                if e < *d {
                    *d = e;
                }
                if *d > max.0 || (*d == max.0 && i < max.1) {
                    max = (*d, i);
                }
            }
            b.max = max;
        }
        let mut best = (f64::NEG_INFINITY, u32::MAX);
        for b in &self.blocks {
            if b.max.0 > best.0 || (b.max.0 == best.0 && b.max.1 < best.1) {
                best = b.max;
            }
        }
        best.1
    }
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
