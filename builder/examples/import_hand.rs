//! What `graspdb hand-import` does, from the builder alone (no CLI build needed), for
//! regenerating the shipped hands in `data/hands/`:
//!
//! ```text
//! cargo run --release -p graspdb-builder --example import_hand -- \
//!     (--urdf|--mjcf) FILE --overlay OVERLAY.toml --out HAND.toml
//! ```
//!
//! It writes the same file as the command (`ImportedHand::to_toml`) and prints the fit of
//! every link and the time the import took.

use graspdb_builder::hand::import::{self, ImportOptions, Overlay};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map(PathBuf::from)
    };
    let out = value("--out").ok_or("--out HAND.toml is required")?;
    let overlay = match value("--overlay") {
        Some(p) => Some(Overlay::from_toml_str(
            &std::fs::read_to_string(&p)?,
            &p.display().to_string(),
        )?),
        None => None,
    };
    let opts = ImportOptions::default();
    let started = std::time::Instant::now();
    let (hand, source) = match (value("--urdf"), value("--mjcf")) {
        (Some(u), _) => (import::import_urdf(&u, overlay.as_ref(), &opts)?, u),
        (None, Some(m)) => (import::import_mjcf(&m, overlay.as_ref(), &opts)?, m),
        (None, None) => return Err("give --urdf FILE or --mjcf FILE".into()),
    };
    let seconds = started.elapsed().as_secs_f64();
    let name = source.file_name().map_or_else(
        || source.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    std::fs::write(&out, hand.to_toml(&name)?)?;
    for f in &hand.fits {
        println!("{f}");
    }
    println!(
        "{}: worst IoU {:.3}, imported in {seconds:.2} s -> {}",
        hand.model.name,
        hand.worst_iou(),
        out.display()
    );
    Ok(())
}
