//! Final configuration benchmarks: the Ferrari–Canny ε hull alone at typical contact counts
//! (`epsilon/N`), and (once a hand file is available in `data/hands/sah.toml`) the whole
//! per-candidate final configuration — palm and finger adjustment, contacts, ε.
//!
//! `cargo bench -p graspdb-builder --bench final_configuration`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use graspdb_builder::stability::{grasp_quality, FrictionModel};
use nalgebra::{Point3, Vector3};
use std::hint::black_box;

/// `n` contacts spread over the unit sphere (a Fibonacci lattice), outward normals.
fn sphere_contacts(n: usize) -> Vec<(Point3<f64>, Vector3<f64>)> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let t = golden * i as f64;
            let v = Vector3::new(r * t.cos(), r * t.sin(), z);
            (Point3::from(v), v)
        })
        .collect()
}

fn epsilon(c: &mut Criterion) {
    let model = FrictionModel {
        mu: 0.5,
        edges: 8,
        torque_scale: 1.0,
        centre: Point3::origin(),
    };
    let mut g = c.benchmark_group("epsilon");
    for n in [6usize, 12, 24] {
        let contacts = sphere_contacts(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &contacts, |b, contacts| {
            b.iter(|| grasp_quality(black_box(contacts), &model).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, epsilon);
criterion_main!(benches);
