//! `graspdb export`: the object, the posed hand and the contacts of grasps or placements, as
//! a binary glTF or a coloured PLY scene (the selection: `graspdb_app::show`).

use crate::selection::Selection;
use anyhow::{bail, Context};
use graspdb_builder::scene::{glb, ply};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub selection: Selection,
    /// Output scene: `.glb` (binary glTF: one node and one material per part) or `.ply`
    /// (one mesh, per-vertex colours).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let ext = args
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "glb" && ext != "ply" {
        bail!(
            "--out {}: the scene format comes from the extension, .glb or .ply",
            args.out.display()
        );
    }
    let selected = args.selection.select()?;
    let scene = selected.combined_scene();
    let bytes = match ext.as_str() {
        "glb" => glb::glb_bytes(&scene)?,
        _ => ply::ply_bytes(&scene)?,
    };
    crate::out::write_file(&args.out, |w| w.write_all(&bytes))
        .with_context(|| format!("could not write {}", args.out.display()))?;
    let (v, t) = scene.counts();
    eprintln!(
        "wrote {}: {} parts ({} {} shown{}), {v} vertices, {t} triangles",
        args.out.display(),
        scene.parts.len(),
        selected.shown.len(),
        selected.kind(),
        selected
            .hand
            .as_ref()
            .map(|h| format!(", hand {h}"))
            .unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}
