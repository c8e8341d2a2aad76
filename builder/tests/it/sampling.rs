//! Farthest-point vertex sampling: determinism, coverage and uniformity over the surface
//! (not over the vertices), checked against geometric truth.

use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::uv_sphere;
use nalgebra::Point3;
use proptest::prelude::*;

/// The unit square in z = 0 on a grid whose columns are 4× denser for x < 0.5:
/// 80 % of the vertices cover 50 % of the area.
fn skewed_square() -> SurfaceMesh {
    let mut xs: Vec<f64> = (0..160).map(|i| 0.5 * i as f64 / 160.0).collect();
    xs.extend((0..=40).map(|i| 0.5 + 0.5 * i as f64 / 40.0));
    let ny = 41;
    let mut pos = Vec::new();
    for &x in &xs {
        for j in 0..ny {
            pos.push(Point3::new(x, j as f64 / (ny - 1) as f64, 0.0));
        }
    }
    let mut tris = Vec::new();
    for i in 0..xs.len() as u32 - 1 {
        for j in 0..ny as u32 - 1 {
            let a = i * ny as u32 + j;
            let b = a + ny as u32;
            tris.push([a, b, b + 1]);
            tris.push([a, b + 1, a + 1]);
        }
    }
    SurfaceMesh::new(pos, tris)
}

/// A UV sphere of radius 1 (poles included).
fn sphere(n_lat: usize, n_lon: usize) -> SurfaceMesh {
    uv_sphere(1.0, n_lat, n_lon)
}

fn dist(m: &SurfaceMesh, a: u32, b: u32) -> f64 {
    (m.positions[a as usize] - m.positions[b as usize]).norm()
}

#[test]
fn all_vertices_when_m_is_at_least_the_count() {
    let m = sphere(6, 8);
    let n = m.vertex_count();
    assert_eq!(sample_vertices(&m, n, 1), (0..n as u32).collect::<Vec<_>>());
    assert_eq!(sample_vertices(&m, n + 10, 1).len(), n);
    assert!(sample_vertices(&m, 0, 1).is_empty());
}

#[test]
fn deterministic_per_seed_and_distinct() {
    let m = sphere(30, 60);
    let a = sample_vertices(&m, 200, 7);
    assert_eq!(a, sample_vertices(&m, 200, 7));
    let mut sorted = a.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), 200);
    let starts: std::collections::HashSet<u32> =
        (0..10).map(|s| sample_vertices(&m, 5, s)[0]).collect();
    assert!(
        starts.len() > 5,
        "seeds do not change the start: {starts:?}"
    );
}

#[test]
fn samples_follow_area_not_vertex_density() {
    let m = skewed_square();
    let left_vertices = m.positions.iter().filter(|p| p.x < 0.5).count() as f64;
    assert!(left_vertices / m.vertex_count() as f64 > 0.75);
    for seed in 0..4 {
        let s = sample_vertices(&m, 100, seed);
        let left = s
            .iter()
            .filter(|&&i| m.positions[i as usize].x < 0.5)
            .count() as f64;
        let frac = left / s.len() as f64;
        // The left half is half the area: expect ~50 %, far from the 80 % of vertices.
        assert!(
            (frac - 0.5).abs() < 0.1,
            "seed {seed}: {frac} of the samples on the left"
        );
    }
}

#[test]
fn samples_cover_the_sphere_evenly() {
    // For m points spread evenly on the unit sphere, each owns ≈ 4π/m of area, a cap of
    // angular radius ≈ 2/√m: the covering radius should be near that, and never worse than
    // the minimum separation (the farthest-point guarantee).
    let m = sphere(60, 120);
    let k = 300;
    let s = sample_vertices(&m, k, 3);
    let cover = (0..m.vertex_count() as u32)
        .map(|v| {
            s.iter()
                .map(|&q| dist(&m, v, q))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    let mut sep = f64::INFINITY;
    for (i, &a) in s.iter().enumerate() {
        for &b in &s[i + 1..] {
            sep = sep.min(dist(&m, a, b));
        }
    }
    let ideal = 2.0 / (k as f64).sqrt();
    assert!(cover <= sep + 1e-12, "cover {cover} > separation {sep}");
    assert!(
        cover < 1.5 * ideal && sep > 0.5 * ideal,
        "cover {cover}, sep {sep}, ideal {ideal}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Farthest-point property on random clouds: covering radius ≤ minimum separation.
    #[test]
    fn farthest_point_cover_never_exceeds_separation(
        pts in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 10..120),
        k in 2usize..10,
        seed in any::<u64>(),
    ) {
        let pos: Vec<Point3<f64>> = pts.iter().map(|&(x, y, z)| Point3::new(x, y, z)).collect();
        let n = pos.len() as u32;
        let tris: Vec<[u32; 3]> = (0..n - 2).map(|i| [i, i + 1, i + 2]).collect();
        let m = SurfaceMesh::new(pos, tris);
        let s = sample_vertices(&m, k, seed);
        prop_assert_eq!(s.len(), k);
        let cover = (0..n)
            .map(|v| s.iter().map(|&q| dist(&m, v, q)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max);
        let mut sep = f64::INFINITY;
        for (i, &a) in s.iter().enumerate() {
            for &b in &s[i + 1..] {
                sep = sep.min(dist(&m, a, b));
            }
        }
        prop_assert!(cover <= sep + 1e-12);
    }
}

/// Plain O(n·m) farthest-point sampling from a given start (ties → lowest index).
fn reference_fps(m: &SurfaceMesh, k: usize, start: u32) -> Vec<u32> {
    let mut d = vec![f64::INFINITY; m.vertex_count()];
    let mut out = vec![start];
    while out.len() < k {
        let c = m.positions[*out.last().unwrap() as usize];
        for (i, di) in d.iter_mut().enumerate() {
            *di = di.min((m.positions[i] - c).norm_squared());
        }
        let mut best = 0;
        for i in 0..d.len() {
            if d[i] > d[best] {
                best = i;
            }
        }
        out.push(best as u32);
    }
    out
}

#[test]
fn blocked_search_equals_plain_farthest_point_sampling() {
    for (mesh, k) in [(sphere(40, 80), 250), (skewed_square(), 120)] {
        for seed in 0..3 {
            let s = sample_vertices(&mesh, k, seed);
            assert_eq!(s, reference_fps(&mesh, k, s[0]), "seed {seed}");
        }
    }
}
