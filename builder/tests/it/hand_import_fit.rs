//! The four robot descriptions the project ships hands for, imported with the default fitter
//! and their overlays: every link's volume IoU against its collision geometry (the importer's
//! report: 20 000 uniform samples, whose estimator `hand_fitting.rs` checks against analytic
//! volumes) is at least 0.8, and the hand file written is byte for byte the one shipped in
//! `data/hands/` (so a shipped hand needs nothing but its overlay: issue 13). Skipped with a
//! printed reason when `../shared/data` is absent.

use graspdb_builder::hand::import::{self, ImportOptions, ImportedHand, Overlay};
use std::path::Path;

const MIN_IOU: f64 = 0.8;

fn overlay(file: &str) -> Overlay {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/hands")
        .join(file);
    Overlay::from_toml_str(&std::fs::read_to_string(&path).unwrap(), file).unwrap()
}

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

fn run(description: &str, urdf: bool, overlay_file: &str, shipped: &str) {
    let Some(path) = graspdb_fixtures::shared_data::shared_file(description) else {
        return;
    };
    let ov = overlay(overlay_file);
    let opts = ImportOptions::default();
    let started = std::time::Instant::now();
    let hand = if urdf {
        import::import_urdf(&path, Some(&ov), &opts)
    } else {
        import::import_mjcf(&path, Some(&ov), &opts)
    }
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
        .join(shipped);
    let on_disk = std::fs::read_to_string(&path).unwrap();
    assert!(
        written == on_disk,
        "data/hands/{shipped} is not what `graspdb hand-import` makes from {description} with \
         {overlay_file}; regenerate it with that command"
    );
}

#[test]
fn barrett_links_fit_with_iou_above_0_8() {
    run(
        "hands/barrett_bh8/urdf/bh282_flat.urdf",
        true,
        "barrett_bh8_urdf.overlay.toml",
        "barrett_bh8_urdf.toml",
    );
}

#[test]
fn allegro_links_fit_with_iou_above_0_8() {
    run(
        "hands/allegro_menagerie/right_hand.xml",
        false,
        "allegro.overlay.toml",
        "allegro.toml",
    );
}

#[test]
fn shadow_links_fit_with_iou_above_0_8() {
    run(
        "hands/shadow_hand_menagerie/right_hand.xml",
        false,
        "shadow.overlay.toml",
        "shadow.toml",
    );
}

#[test]
fn franka_links_fit_with_iou_above_0_8() {
    run(
        "hands/franka_hand_menagerie/hand.xml",
        false,
        "franka_hand.overlay.toml",
        "franka_hand.toml",
    );
}
