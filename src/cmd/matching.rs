//! `graspdb match`: ranked hand placements for one object, before the final configuration
//! (the paper's Fig. 6 candidates).

use crate::out::outln;
use graspdb_schema::BuildParameters;
use serde_json::json;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: crate::mesh_args::MeshFile,
    /// A hand file (TOML) or a built-in hand name (default: sah).
    #[arg(long, value_name = "FILE|NAME", default_value = graspdb_app::input::DEFAULT_HAND)]
    pub hand: String,
    /// Preshape name in the hand file; an unknown name lists the hand's preshapes.
    #[arg(long)]
    pub preshape: String,
    /// The N best placements (by Ds, before the final configuration).
    #[arg(short = 'k', long = "top", value_name = "N", default_value_t = 10)]
    pub k: usize,
    /// Print JSON: {"object", "object_scale", "hand", "preshape", "placements": [{"rank",
    /// "sample", "vertex", "position", "pose", "dissimilarity", "shape_index",
    /// "symmetry_distance"}]}.
    #[arg(long)]
    pub json: bool,
    /// Number of object samples m.
    #[arg(long, default_value_t = BuildParameters::default().sampling.samples)]
    pub samples: u32,
    /// ΔS of the QSD filter.
    #[arg(long, default_value_t = BuildParameters::default().matching.shape_index_tolerance)]
    pub shape_index_tolerance: f64,
    /// Fraction of the QSD survivors kept by the symmetry filter.
    #[arg(long, default_value_t = BuildParameters::default().matching.symmetry_keep)]
    pub symmetry_keep: f64,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut params = BuildParameters::default();
    params.sampling.samples = args.samples;
    params.matching.shape_index_tolerance = args.shape_index_tolerance;
    params.matching.symmetry_keep = args.symmetry_keep;

    let load = args.input.scale.load_options()?;
    let report = graspdb_app::plan::match_placements(
        &args.input.mesh,
        &load,
        &args.hand,
        &args.preshape,
        &params,
    )?;
    let (object, object_scale) = (
        &report.inputs.object.name,
        report.inputs.object.prepared.object_scale,
    );
    let model = &report.inputs.hand.model;
    let (descriptors, outcome) = (&report.descriptors, &report.outcome);
    eprintln!(
        "{object}: {} samples ({} not describable), pruned by shape index {}, \
         pruned by symmetry {}, scored {}, invalid {}",
        descriptors.len(),
        report.undescribed,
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
        crate::out::print_json(&out)?;
    } else {
        outln!(
            "{object} (scale {object_scale:.6}), hand {}, preshape {}",
            model.name,
            args.preshape
        )?;
        outln!(
            "{:>4} {:>6} {:>10} {:>7} {:>9}  patch centre (m)",
            "rank",
            "sample",
            "Ds",
            "Si",
            "Sd"
        )?;
        for (rank, p) in top {
            let c = descriptors
                .get(p.sample as usize)
                .map(|d| d.position)
                .unwrap_or([f64::NAN; 3]);
            outln!(
                "{rank:>4} {:>6} {:>10.4} {:>7.3} {:>9.4}  {:.4} {:.4} {:.4}",
                p.sample,
                p.dissimilarity,
                p.shape_index,
                p.symmetry_distance,
                c[0],
                c[1],
                c[2]
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
