//! `graspdb build`: build or update a grasp store (see `graspdb_builder::build`).

use graspdb_builder::build::{geometry::GeometryStages, run_build, shard::Shard, BuildOptions};
use graspdb_schema::BuildParameters;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Store directory (created if missing).
    #[arg(long)]
    store: PathBuf,
    /// Mesh files (obj, off, ply, stl), folders of them, and objects.toml manifests.
    #[arg(long, num_args = 1.., required = true)]
    objects: Vec<PathBuf>,
    /// Hand model files (TOML). Default: data/hands/sah.toml, or the hands already stored.
    #[arg(long)]
    hand: Vec<PathBuf>,
    /// Preshapes to build (default: all of each hand).
    #[arg(long)]
    preshape: Vec<String>,
    /// Samples per object (m).
    #[arg(long)]
    samples: Option<u32>,
    /// Scale objects to this longest side (m) unless the manifest says otherwise.
    #[arg(long)]
    longest_side: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Build only shard I of N (0-based), objects split by a stable hash of their name.
    #[arg(long)]
    shard: Option<Shard>,
    /// Store generations to keep.
    #[arg(long, default_value_t = graspdb_store::DEFAULT_KEEP)]
    keep: usize,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    if let Some(j) = a.jobs {
        rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build_global()?;
    }
    let mut params = BuildParameters::default();
    if let Some(m) = a.samples {
        params.sampling.samples = m;
    }
    if let Some(l) = a.longest_side {
        anyhow::ensure!(
            l.is_finite() && l > 0.0,
            "--longest-side {l}: must be positive"
        );
    }
    let mut hands = a.hand;
    let default_hand = PathBuf::from("data/hands/sah.toml");
    let store_has_hands = graspdb_store::Store::current_generation_id(&a.store)
        .ok()
        .flatten()
        .is_some();
    if hands.is_empty() && !store_has_hands && default_hand.is_file() {
        hands.push(default_hand);
    }
    let opts = BuildOptions {
        store: a.store,
        objects: a.objects,
        hands,
        preshapes: a.preshape,
        params,
        longest_side: a.longest_side,
        shard: a.shard,
        keep: a.keep,
        progress: true,
    };
    let s = run_build(&opts, &GeometryStages)?;
    println!(
        "generation {}: {} objects ({} unchanged), {} units built, {} skipped, {} grasps ({} stable), {} failed, {:.2} s",
        s.generation,
        s.objects,
        s.objects_skipped,
        s.units_built,
        s.units_skipped,
        s.grasps,
        s.stable,
        s.failed.len(),
        s.wall_seconds
    );
    for f in &s.failed {
        eprintln!("failed: {}: {}", f.file, f.reason);
    }
    Ok(if s.failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}
