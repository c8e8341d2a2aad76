//! `graspdb match`: ranked hand placements for one object, before the final configuration
//! (the paper's Fig. 6 candidates).

use anyhow::Context;
use graspdb_builder::descriptor::patch::describe_samples;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::matching::hand_patch::{descriptor_params, hand_patch};
use graspdb_builder::matching::match_object;
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_schema::{BuildParameters, HandModel, PatchDescriptor};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Object mesh (OBJ, OFF, PLY or STL).
    #[arg(long)]
    pub mesh: PathBuf,
    /// Scale the object so that its longest bounding-box side is this long (m), e.g. 0.30.
    #[arg(long)]
    pub longest_side: Option<f64>,
    /// Hand model (TOML), e.g. data/hands/sah.toml.
    #[arg(long)]
    pub hand: PathBuf,
    /// Preshape name in the hand file.
    #[arg(long)]
    pub preshape: String,
    /// How many placements to print.
    #[arg(short = 'k', default_value_t = 10)]
    pub k: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Number of object samples m.
    #[arg(long, default_value_t = 1000)]
    pub samples: u32,
    /// ΔS of the QSD filter.
    #[arg(long, default_value_t = 0.3)]
    pub shape_index_tolerance: f64,
    /// Fraction of the QSD survivors kept by the symmetry filter.
    #[arg(long, default_value_t = 1.0 / 3.0)]
    pub symmetry_keep: f64,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut params = BuildParameters::default();
    params.sampling.samples = args.samples;
    params.matching.shape_index_tolerance = args.shape_index_tolerance;
    params.matching.symmetry_keep = args.symmetry_keep;

    let loaded = load_mesh(&args.mesh)?;
    let mut mesh = loaded.mesh;
    let object_scale = match args.longest_side {
        Some(side) => {
            anyhow::ensure!(
                side.is_finite() && side > 0.0,
                "--longest-side {side}: must be a positive length in metres"
            );
            scale_to_longest_side(&mut mesh, side)
        }
        None => 1.0,
    };
    let object = args
        .mesh
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();

    let text = std::fs::read_to_string(&args.hand)
        .with_context(|| format!("reading hand file {}", args.hand.display()))?;
    let model = HandModel::from_toml_str(&text, &args.hand.display().to_string())?;
    let kin = HandKinematics::new(&model)?;
    let hand = hand_patch(&kin, &args.preshape, &params.hand_mesh, &params.geodesic)?;

    let samples = sample_vertices(
        &mesh,
        params.sampling.samples as usize,
        params.sampling.seed,
    );
    let mut descriptors: Vec<PatchDescriptor> = Vec::with_capacity(samples.len());
    let mut failed = 0usize;
    for (vertex, d) in samples.iter().zip(describe_samples(
        &mesh,
        &samples,
        &descriptor_params(&params.geodesic),
    )) {
        match d {
            Ok(d) => descriptors.push(d),
            Err(e) => {
                failed += 1;
                tracing::warn!("{}: vertex {vertex}: {e}", args.mesh.display());
            }
        }
    }
    let outcome = match_object(&hand.descriptor, &descriptors, &params.matching)?;
    eprintln!(
        "{object}: {} samples ({failed} not describable), pruned by shape index {}, \
         pruned by symmetry {}, scored {}, invalid {}",
        descriptors.len(),
        outcome.pruned_by_shape_index,
        outcome.pruned_by_symmetry,
        outcome.scored,
        outcome.invalid
    );

    let top = outcome.placements.iter().take(args.k).enumerate();
    if args.json {
        let placements: Vec<_> = top
            .map(|(rank, p)| {
                let d = descriptors.get(p.sample as usize);
                json!({
                    "rank": rank,
                    "sample": p.sample,
                    "vertex": d.map(|d| d.vertex),
                    "position": d.map(|d| d.position),
                    "pose": {"translation": p.pose.translation, "rotation": p.pose.rotation},
                    "dissimilarity": p.dissimilarity,
                    "shape_index": p.shape_index,
                    "symmetry_distance": p.symmetry_distance,
                })
            })
            .collect();
        let out = json!({
            "object": object,
            "object_scale": object_scale,
            "hand": model.name,
            "preshape": args.preshape,
            "placements": placements,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{object} (scale {object_scale:.6}), hand {}, preshape {}",
            model.name, args.preshape
        );
        println!(
            "{:>4} {:>6} {:>10} {:>7} {:>9}  patch centre (m)",
            "rank", "sample", "Ds", "Si", "Sd"
        );
        for (rank, p) in top {
            let c = descriptors
                .get(p.sample as usize)
                .map(|d| d.position)
                .unwrap_or([f64::NAN; 3]);
            println!(
                "{rank:>4} {:>6} {:>10.4} {:>7.3} {:>9.4}  {:.4} {:.4} {:.4}",
                p.sample, p.dissimilarity, p.shape_index, p.symmetry_distance, c[0], c[1], c[2]
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
