//! The hand mesh of one preshape (SAH `paper_closed`, 2.2 mm grid): FK, signed-distance grid,
//! marching tetrahedra, largest component, normals and contact zone. Target: < 200 ms.
//!
//! `cargo bench -p graspdb-builder --bench hand_mesh`

use criterion::{criterion_group, criterion_main, Criterion};
use graspdb_builder::hand::signed_distance::signed_distance_grid;
use graspdb_builder::hand::{hand_mesh, HandKinematics, DEFAULT_SPACING};
use graspdb_schema::HandModel;

fn bench(c: &mut Criterion) {
    let path = format!("{}/../data/hands/sah.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("data/hands/sah.toml");
    let model = HandModel::from_toml_str(&text, &path).expect("valid hand");
    let kin = HandKinematics::new(&model).expect("valid hand");
    let q = kin.preshape("paper_closed").expect("preshape");
    let mut g = c.benchmark_group("hand_mesh");
    g.sample_size(20);
    g.bench_function("sah_paper_closed_2.2mm", |b| {
        b.iter(|| hand_mesh(&kin, &q, DEFAULT_SPACING).expect("mesh"))
    });
    let bodies = kin.bodies(&q);
    g.bench_function("sah_paper_closed_grid_only", |b| {
        b.iter(|| signed_distance_grid(&bodies, DEFAULT_SPACING).expect("grid"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
