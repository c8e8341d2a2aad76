//! `graspdb hand-mesh`: the closed hand mesh of one preshape, written as PLY with vertex
//! normals, and a one-line summary (or JSON with `--json`).

use crate::out::outln;
use anyhow::Context;
use graspdb_builder::hand::hand_mesh::is_closed;
use graspdb_builder::hand::{hand_mesh, HandKinematics, HandMesh, DEFAULT_SPACING};
use graspdb_builder::mesh::ply_write::{write_ply_with, PlyOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// A hand file (TOML) or a built-in hand name, e.g. sah.
    #[arg(long, value_name = "FILE|NAME")]
    hand: String,
    /// Preshape name; an unknown name lists the ones the hand defines.
    #[arg(long)]
    preshape: String,
    /// Output PLY file.
    #[arg(long)]
    out: PathBuf,
    /// Grid spacing of the signed-distance grid (m).
    #[arg(long, default_value_t = DEFAULT_SPACING)]
    grid_spacing: f64,
    /// Write ASCII PLY instead of binary little-endian.
    #[arg(long)]
    ascii: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let model = graspdb_app::input::load_hand(&args.hand)?.model;
    graspdb_app::input::check_preshape(&model, &args.preshape)?;
    let kin = HandKinematics::new(&model)?;
    let joints = kin.preshape(&args.preshape)?;
    // The mesh's errors (grid too large, no surface) do not know which hand they are about.
    let hm = hand_mesh(&kin, &joints, args.grid_spacing)
        .with_context(|| format!("--hand {}, preshape {}", args.hand, args.preshape))?;
    write_ply(&hm, &args.out, args.ascii)
        .with_context(|| format!("writing {}", args.out.display()))?;
    let closed = is_closed(&hm.mesh);
    let volume = hm.mesh.signed_volume();
    let cv = hm.contact_vertex as usize;
    let cp = hm.mesh.positions.get(cv).map(|p| [p.x, p.y, p.z]);
    if args.json {
        let n = hm.contact_normal;
        let j = serde_json::json!({
            "hand": model.name,
            "preshape": args.preshape,
            "out": args.out.display().to_string(),
            "grid_spacing": args.grid_spacing,
            "vertices": hm.mesh.positions.len(),
            "faces": hm.mesh.triangles.len(),
            "closed": closed,
            "volume": volume,
            "area": hm.mesh.area(),
            "dropped_components": hm.dropped_components,
            "contact_vertex": hm.contact_vertex,
            "contact_point": cp,
            "contact_normal": [n.x, n.y, n.z],
        });
        outln!("{j}")?;
    } else {
        outln!(
            "{} {}: {} vertices, {} faces, {}, volume {:.4e} m³, contact vertex {} -> {}",
            model.name,
            args.preshape,
            hm.mesh.positions.len(),
            hm.mesh.triangles.len(),
            if closed { "closed" } else { "NOT closed" },
            volume,
            hm.contact_vertex,
            args.out.display()
        )?;
    }
    Ok(if closed {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// PLY with `x y z nx ny nz` (float) per vertex, `vertex_indices` (uchar count, int) per
/// face and the contact vertex in a `comment contact_vertex N` line (docs/design/hand.md),
/// written through a sibling file and renamed.
fn write_ply(hm: &HandMesh, path: &std::path::Path, ascii: bool) -> std::io::Result<()> {
    let opts = PlyOptions {
        ascii,
        comments: vec![
            "graspdb hand mesh, hand root frame, metres".to_string(),
            format!("contact_vertex {}", hm.contact_vertex),
        ],
        signed_indices: true,
    };
    crate::out::write_file(path, |w| write_ply_with(&hm.mesh, &opts, w))
}
