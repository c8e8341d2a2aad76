//! Fast marching and patch descriptors (issue 3 targets: one truncated FMM patch at R = 30 mm
//! on a 20k-vertex, 30 cm object < 1 ms; all 1000 descriptors of such an object < 0.5 s on 2
//! cores; the paper's three objects scaled to 30 cm).
//!
//! `cargo bench -p graspdb-builder --bench geodesic`; the paper's objects alone:
//! `cargo bench -p graspdb-builder --bench geodesic -- --warm-up-time 1 --measurement-time 5 '_cgal|_gatech|_laas'`.
//! `builder/examples/descriptor_stages.rs` splits the same work into stages, in CPU time.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use graspdb_builder::descriptor::{describe_samples_with, DescriptorParams};
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::torus;
use graspdb_fixtures::shared_data::shared_file;

/// A 30 cm torus (tube radius 5 cm) with 200 × 100 = 20 000 vertices.
fn object_20k() -> SurfaceMesh {
    torus(0.1, 0.05, 200, 100)
}

fn fmm_patch(c: &mut Criterion) {
    let mesh = object_20k();
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let mut source = 0u32;
    c.bench_function("fmm_patch_20k_R30mm", |b| {
        b.iter(|| {
            source = (source + 7919) % mesh.vertex_count() as u32;
            black_box(fm.run(&mesh, &topo, source, 0.03).touched().len())
        })
    });
}

fn descriptors(c: &mut Criterion) {
    let mesh = object_20k();
    let topo = MeshTopology::new(&mesh);
    let samples = sample_vertices(&mesh, 1000, 0x5A4D_2011);
    let params = DescriptorParams::default();
    let mut group = c.benchmark_group("descriptors");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("all_1000_torus_20k", |b| {
        b.iter(|| {
            black_box(describe_samples_with(
                &mesh, &topo, &samples, &params, false,
            ))
        })
    });
    for name in [
        "elephant_cgal.off",
        "horse_gatech.ply",
        "mug_laas_move3d.off",
    ] {
        // shared_file prints the skip reason when the data is absent.
        let Some(path) = shared_file(&format!("meshes/{name}")) else {
            continue;
        };
        let mut mesh = match load_mesh(&path) {
            Ok(l) => l.mesh,
            Err(e) => {
                eprintln!("skipped {name}: {e}");
                continue;
            }
        };
        scale_to_longest_side(&mut mesh, 0.30);
        let samples = sample_vertices(&mesh, 1000, 0x5A4D_2011);
        group.bench_function(format!("all_1000_{name}_topology_included"), |b| {
            b.iter(|| {
                let topo = MeshTopology::new(&mesh);
                black_box(describe_samples_with(
                    &mesh, &topo, &samples, &params, false,
                ))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, fmm_patch, descriptors);
criterion_main!(benches);
