//! Mesh input and sampling speed: loading the 48k-vertex GaTech horse (binary PLY) and the
//! YCB banana (OBJ), and farthest-point sampling of m = 1000 vertices on the horse.
//! `cargo bench -p graspdb-builder --bench mesh_io`. Shared meshes are skipped when absent
//! (a generated 50k-vertex sphere stands in for the sampling bench).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_fixtures::analytic_meshes::uv_sphere;
use graspdb_fixtures::shared_data::shared_file;

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("mesh_io");
    g.sample_size(20);
    let mut horse = None;
    if let Some(path) = shared_file("meshes/horse_gatech.ply") {
        g.bench_function("load horse_gatech.ply (48k V, binary PLY)", |b| {
            b.iter(|| black_box(load_mesh(&path).unwrap()))
        });
        horse = load_mesh(&path).ok().map(|m| m.mesh);
    }
    if let Some(path) = shared_file("meshes/banana_ycb011.obj") {
        g.bench_function("load banana_ycb011.obj (8k V, OBJ with UV seams)", |b| {
            b.iter(|| black_box(load_mesh(&path).unwrap()))
        });
    }
    if let Some(path) = shared_file("meshes/teddy.off") {
        g.bench_function("load teddy.off (12.5k V, OFF)", |b| {
            b.iter(|| black_box(load_mesh(&path).unwrap()))
        });
    }
    let (name, mesh) = match horse {
        Some(m) => ("sample m=1000 on horse_gatech (48k V)", m),
        None => (
            "sample m=1000 on a 50k-vertex sphere",
            uv_sphere(0.15, 200, 250),
        ),
    };
    g.bench_function(name, |b| {
        b.iter(|| black_box(sample_vertices(&mesh, 1000, 1)))
    });
    g.finish();
}

criterion_group!(mesh_io, benches);
criterion_main!(mesh_io);
