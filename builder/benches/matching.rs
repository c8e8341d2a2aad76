//! One preshape's hand patch matched against the 1000 patches of one object (target < 20 ms).
//!
//! The patches are analytic: the normal variation of a quadric patch with principal curvatures
//! (κ1, κ2) at geodesic polar coordinates (ρ, θ) is cos(ρ·√(κ1²cos²θ + κ2²sin²θ)), with κ drawn
//! from a fixed sequence spanning caps, cylinders, saddles and planes, so the filters prune as
//! they would on a real object. Ds costs the same whatever the values, so this measures the
//! matching stage alone, separate from the descriptors.
//!
//! Run: `cargo bench -p graspdb-builder --bench matching`.

use criterion::{criterion_group, criterion_main, Criterion};
use graspdb_builder::matching::match_object;
use graspdb_schema::params::MatchingParams;
use graspdb_schema::PatchDescriptor;
use std::f64::consts::{PI, TAU};
use std::hint::black_box;

const M: usize = 8;
const K: usize = 50;
const R: f64 = 0.030;

fn analytic_patch(vertex: u32, k1: f64, k2: f64, roll: f64) -> PatchDescriptor {
    let (kmin, kmax) = if k1 <= k2 { (k1, k2) } else { (k2, k1) };
    let mut nv = Vec::with_capacity(M * K);
    for m in 0..M {
        let rho = R * (m + 1) as f64 / M as f64;
        for k in 0..K {
            let th = TAU * k as f64 / K as f64 + roll;
            let kn = (kmin * kmin * th.cos().powi(2) + kmax * kmax * th.sin().powi(2)).sqrt();
            nv.push((rho * kn).min(PI).cos() as f32);
        }
    }
    let denom = kmax - kmin;
    let umbilic = denom.abs() < 1e-6 * (kmax.abs() + kmin.abs() + 1e-9);
    let si = if kmax == 0.0 && kmin == 0.0 {
        0.0
    } else if umbilic {
        (kmax + kmin).signum()
    } else {
        -(2.0 / PI) * ((kmax + kmin) / denom).atan()
    };
    let (s, c) = roll.sin_cos();
    PatchDescriptor {
        vertex,
        position: [0.001 * vertex as f64, 0.0, 0.0],
        frame: [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]],
        kappa_min: kmin,
        kappa_max: kmax,
        shape_index: si,
        curvedness: ((kmin * kmin + kmax * kmax) / 2.0).sqrt(),
        symmetry_distance: 1e-3 * ((vertex * 7919) % 1000) as f64,
        umbilic,
        circles: M as u16,
        points: K as u16,
        normal_variation: nv,
        circle_complete: vec![true; M],
    }
}

fn objects() -> Vec<PatchDescriptor> {
    (0..1000u32)
        .map(|i| {
            // A low-discrepancy walk over curvatures in [−60, 60] 1/m.
            let a = ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 120.0;
            let b = ((i as f64 * 0.414_213_562_37).fract() - 0.5) * 120.0;
            analytic_patch(i, a, b, (i as f64 * 0.1).rem_euclid(TAU))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    // Closed-preshape-like hand patch: a cylinder of radius 30 mm seen with negated normals.
    let hand = analytic_patch(0, 0.0, 1.0 / 0.030, 0.0);
    let objects = objects();
    let defaults = MatchingParams::default();
    let all = MatchingParams {
        shape_index_tolerance: 2.0,
        symmetry_keep: 1.0,
        ..MatchingParams::default()
    };
    let out = match_object(&hand, &objects, &defaults).unwrap_or_default();
    eprintln!(
        "defaults: pruned by Si {}, by symmetry {}, scored {}",
        out.pruned_by_shape_index, out.pruned_by_symmetry, out.scored
    );
    let mut g = c.benchmark_group("match_object");
    g.bench_function("1000_patches_default_filters", |b| {
        b.iter(|| match_object(black_box(&hand), black_box(&objects), &defaults))
    });
    g.bench_function("1000_patches_all_scored", |b| {
        b.iter(|| match_object(black_box(&hand), black_box(&objects), &all))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
