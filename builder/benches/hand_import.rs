//! Import plus fit of the Shadow hand (MuJoCo Menagerie `right_hand.xml`, with the shipped
//! overlay): MJCF parsing, mesh loading, every link's superellipsoid fit and fit report, the
//! derived parts and validation. Target: < 5 s. Skipped, with the reason printed, when
//! `../shared/data` is absent.
//!
//! `cargo bench -p graspdb-builder --bench hand_import`

use criterion::{criterion_group, criterion_main, Criterion};
use graspdb_builder::hand::import::{import_mjcf, ImportOptions, Overlay};

fn bench(c: &mut Criterion) {
    let Some(path) =
        graspdb_fixtures::shared_data::shared_file("hands/shadow_hand_menagerie/right_hand.xml")
    else {
        return;
    };
    let overlay_path = format!(
        "{}/../data/hands/shadow.overlay.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&overlay_path).expect("data/hands/shadow.overlay.toml");
    let overlay = Overlay::from_toml_str(&text, &overlay_path).expect("valid overlay");
    let opts = ImportOptions::default();
    let mut g = c.benchmark_group("hand_import");
    g.sample_size(10);
    g.bench_function("shadow_mjcf_import_and_fit", |b| {
        b.iter(|| import_mjcf(&path, Some(&overlay), &opts).expect("imports"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
