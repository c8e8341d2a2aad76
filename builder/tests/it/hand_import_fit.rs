//! The four robot descriptions the project ships hands for, imported with the default fitter
//! and their overlays: every link's volume IoU against its collision geometry (the importer's
//! report: 20 000 uniform samples, whose estimator `hand_fitting.rs` checks against analytic
//! volumes) is at least 0.8, and the hand file written is byte for byte the one shipped in
//! `data/hands/` (so a shipped hand needs nothing but its overlay: issue 13). Skipped with a
//! printed reason when `../shared/data` is absent.

use crate::imported_hands::{self, ImportedHandCase};
use graspdb_builder::hand::import::{ImportOptions, ImportedHand};
use std::path::Path;

const MIN_IOU: f64 = 0.8;

fn check(tag: &str, hand: &ImportedHand) {
    for f in &hand.fits {
        println!("{tag} {f}");
    }
    let bad: Vec<String> = hand
        .fits
        .iter()
        .filter(|f| f.report.volume_iou.is_nan() || f.report.volume_iou < MIN_IOU)
        .map(|f| format!("{} {:.3}", f.link, f.report.volume_iou))
        .collect();
    assert!(bad.is_empty(), "{tag}: links below IoU {MIN_IOU}: {bad:?}");
    assert!(hand.worst_iou() >= MIN_IOU);
}

fn run(case: &ImportedHandCase) {
    let description = case.description;
    let Some(path) = graspdb_fixtures::shared_data::shared_file(description) else {
        return;
    };
    let ov = case.overlay();
    let opts = ImportOptions::default();
    let started = std::time::Instant::now();
    let hand = case
        .import(&path, Some(&ov), &opts)
        .unwrap_or_else(|e| panic!("{description}: {e}"));
    // For the reader only: speed is measured by criterion benches, never by tests.
    println!(
        "{description}: imported in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    check(description, &hand);
    let source = Path::new(description)
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let written = hand.to_toml(&source).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/hands")
        .join(case.hand);
    let on_disk = std::fs::read_to_string(&path).unwrap();
    assert!(
        written == on_disk,
        "data/hands/{} is not what `graspdb hand-import` makes from {description} with \
         {}; regenerate it with that command",
        case.hand,
        case.overlay
    );
}

/// Each shipped imported hand in turn (every message names the description or the hand).
#[test]
fn imported_hands_fit_with_iou_above_0_8_and_are_their_import() {
    for case in &imported_hands::IMPORTED {
        run(case);
    }
}
