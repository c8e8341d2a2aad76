//! `graspdb build`: build or update a grasp store (see `graspdb_app::build`).

use crate::out::outln;
use crate::progress::TerminalProgress;
use graspdb_app::build::{
    geometry::GeometryStages, run_build_reporting, shard::Shard, BuildOptions,
};
use graspdb_app::input::{SAH_HAND_ORIGIN, SAH_HAND_TOML};
use graspdb_schema::BuildParameters;
use std::path::PathBuf;
use std::process::ExitCode;

/// Exit statuses of `graspdb build`, shown by `--help`.
const EXIT_STATUS_HELP: &str = "Exit status:
  0  every input was built (or was unchanged) and the new generation is current
  3  some inputs failed (each is printed as `failed: FILE: REASON` on stderr and recorded in
     `list --json`'s \"failed\"); the good ones were built and committed
  1  an error stopped the whole build (bad hand file, store busy or unreadable); nothing was
     published and the previous generation stays current
  2  bad command-line flags (nothing was done)";

/// Exit status when some inputs failed but the rest was committed (2 is clap's usage error).
pub const EXIT_SOME_FAILED: u8 = 3;

#[derive(clap::Args)]
#[command(after_help = EXIT_STATUS_HELP)]
pub struct Args {
    /// Store directory (created if missing).
    #[arg(long)]
    store: PathBuf,
    /// Mesh files (obj, off, ply, stl), folders of them, and objects.toml manifests.
    #[arg(long, num_args = 1.., required = true)]
    objects: Vec<PathBuf>,
    /// Hands to build for: a hand file (TOML), the name of a hand already in the store, a
    /// built-in hand (`sah`) or NAME for data/hands/NAME.toml. Repeat for several. Default:
    /// the hands already in the store, else the SAH hand built into this binary (a copy of the
    /// repository's data/hands/sah.toml), so the default does not depend on the working
    /// directory.
    #[arg(long, value_name = "FILE|NAME")]
    hand: Vec<String>,
    /// Preshapes to build (default: all of each hand).
    #[arg(long)]
    preshape: Vec<String>,
    /// Samples per object (m), at least 1.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    samples: Option<u32>,
    /// Contact distance (m): object points within this radial distance of a hand body are
    /// contacts. Default: the build parameters' 1 mm (where the closed hand touches);
    /// `0.006` is the paper's 6 mm rule. Recorded in the store's parameters.
    #[arg(long)]
    contact_distance: Option<f64>,
    /// --longest-side M (unless an objects.toml manifest gives the object's own scale) and
    /// --unit mm|cm|m|in (applied before a manifest `scale`).
    #[command(flatten)]
    scale: crate::mesh_args::MeshScale,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Build only shard I of N (0-based), objects split by a stable hash of their name.
    #[arg(long)]
    shard: Option<Shard>,
    /// Commit a generation after every K objects (in input order), so that a long build that
    /// is killed resumes from the last checkpoint instead of from the start. Default: commit
    /// only at the end. Each checkpoint re-seeds a new generation from the last one (about
    /// the cost of a no-change rebuild).
    #[arg(long, value_name = "K")]
    checkpoint_every: Option<usize>,
    /// Store generations to keep.
    #[arg(long, default_value_t = graspdb_store::DEFAULT_KEEP)]
    keep: usize,
    /// Print the summary as JSON: {"generation", "store_id", "objects", "objects_skipped", "units_built",
    /// "units_skipped", "grasps", "stable", "failed": [{"file", "reason"}], "wall_seconds"}.
    #[arg(long)]
    json: bool,
    /// Input files larger than this are refused (MiB).
    #[arg(long, value_name = "MIB", default_value_t = 512)]
    max_input_mib: u64,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    // A local pool (not `build_global`, which fails when called a second time in a process).
    let pool = match a.jobs {
        Some(j) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(j.max(1))
                .build()?,
        ),
        None => None,
    };
    let mut params = BuildParameters::default();
    if let Some(m) = a.samples {
        params.sampling.samples = m;
    }
    if let Some(d) = a.contact_distance {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "--contact-distance {d}: must be a positive length (m)"
        );
        params.stability.contact_distance = d;
    }
    // Checks --longest-side; the driver applies the same rule per object, with the manifest.
    a.scale.load_options()?;
    let opts = BuildOptions {
        store: a.store,
        objects: a.objects,
        hands: a.hand,
        default_hand: Some((SAH_HAND_ORIGIN.to_string(), SAH_HAND_TOML.to_string())),
        preshapes: a.preshape,
        params,
        longest_side: a.scale.longest_side,
        shard: a.shard,
        keep: a.keep,
        checkpoint_every: a.checkpoint_every,
        unit: a.scale.unit().metres(),
        max_input_bytes: a.max_input_mib.saturating_mul(1024 * 1024),
    };
    let progress = TerminalProgress::default();
    let stages = GeometryStages {
        budget: a.scale.budget(),
    };
    let build = || run_build_reporting(&opts, &stages, &progress);
    let s = match &pool {
        Some(pool) => pool.install(build)?,
        None => build()?,
    };
    if a.json {
        crate::out::print_json(&s)?;
    } else {
        outln!(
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
        )?;
    }
    for f in &s.failed {
        eprintln!("failed: {}: {}", f.file, f.reason);
    }
    Ok(if s.failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_SOME_FAILED)
    })
}
