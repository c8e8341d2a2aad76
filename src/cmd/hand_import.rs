//! `graspdb hand-import`: a hand file from a URDF or MJCF robot description, with fitted
//! superellipsoids and the fit of every link (the importer is
//! `graspdb_builder::hand::import`).

use crate::out::outln;
use anyhow::Context;
use graspdb_builder::hand::import::{self, ImportOptions, Overlay, PackageDirs};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["urdf", "mjcf"])))]
pub struct Args {
    /// A URDF file.
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// An MJCF (MuJoCo XML) file.
    #[arg(long)]
    mjcf: Option<PathBuf>,
    /// The hand file to write (TOML).
    #[arg(long)]
    out: PathBuf,
    /// What the description does not say: palm, palmar direction, fingers, preshapes.
    #[arg(long)]
    overlay: Option<PathBuf>,
    /// Resolve `package://NAME/…` mesh URIs under DIR (repeatable), as NAME=DIR.
    #[arg(long = "package-dir", value_name = "NAME=DIR")]
    package_dirs: Vec<String>,
    /// Print the result (hand, notes, fit per link) as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut packages = PackageDirs::new();
    for p in &args.package_dirs {
        let (name, dir) = p
            .split_once('=')
            .with_context(|| format!("--package-dir {p}: expected NAME=DIR"))?;
        packages.insert(name.to_string(), PathBuf::from(dir));
    }
    let overlay = match &args.overlay {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading overlay {}", path.display()))?;
            Some(Overlay::from_toml_str(&text, &path.display().to_string())?)
        }
        None => None,
    };
    let opts = ImportOptions {
        packages,
        ..ImportOptions::default()
    };
    let (hand, source) = match (&args.urdf, &args.mjcf) {
        (Some(u), _) => (import::import_urdf(u, overlay.as_ref(), &opts)?, u),
        (None, Some(m)) => (import::import_mjcf(m, overlay.as_ref(), &opts)?, m),
        (None, None) => anyhow::bail!("give --urdf FILE or --mjcf FILE"),
    };
    let name = source.file_name().map_or_else(
        || source.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let text = hand.to_toml(&name)?;
    crate::out::write_file(&args.out, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", args.out.display()))?;
    if args.json {
        let j = serde_json::json!({
            "hand": hand.model.name,
            "out": args.out.display().to_string(),
            "links": hand.model.links.len(),
            "joints": hand.model.joints.len(),
            "bodies": hand.model.links.iter().map(|l| l.bodies.len()).sum::<usize>(),
            "worst_volume_iou": hand.worst_iou(),
            "notes": hand.notes,
            "fits": hand.fits,
        });
        outln!("{j}")?;
    } else {
        for n in &hand.notes {
            outln!("note: {n}")?;
        }
        for f in &hand.fits {
            outln!(
                "fit {}: {} bodies, volume IoU {:.3}, largest surface distance {:.4} m",
                f.link,
                f.report.bodies,
                f.report.volume_iou,
                f.report.max_surface_distance
            )?;
        }
        outln!(
            "{}: {} links, {} joints, {} preshapes, worst IoU {:.3} -> {}",
            hand.model.name,
            hand.model.links.len(),
            hand.model.joints.len(),
            hand.model.preshapes.len(),
            hand.worst_iou(),
            args.out.display()
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
