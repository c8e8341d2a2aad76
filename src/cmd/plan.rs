//! `graspdb plan`: the whole pipeline for one object and one preshape, without a store —
//! matching, the final configuration and stability — printing the grasps as `query` does.
//!
//! Every stage parameter the final configuration depends on is a flag, with the pipeline's
//! default (`BuildParameters::default()`) shown by `--help`. When no stable grasp exists, the
//! first line of the diagnostics (stderr, and stdout in text mode; `"reasons"` in the JSON)
//! says so and why, then one line per outcome with how many candidates ended that way. The
//! exit status is 0 either way: "no stable grasp" is an answer, not a failure.

use graspdb_app::json::{GraspJson, GraspsJson};
use graspdb_schema::params::{
    AdjustmentParams, BuildParameters, MatchingParams, SamplingParams, StabilityParams,
};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: crate::mesh_args::MeshFile,
    /// A hand file (TOML) or a built-in hand name (default: sah).
    #[arg(long, value_name = "FILE|NAME", default_value = graspdb_app::input::DEFAULT_HAND)]
    hand: String,
    /// Preshape name, as in the hand file; an unknown name lists the hand's preshapes.
    #[arg(long)]
    preshape: String,
    /// The N best grasps, in rank order (stable first, then ε, then Ds).
    #[arg(short = 'k', long = "top", value_name = "N", default_value_t = 10)]
    k: usize,
    /// Print `{"object", "object_scale", "hand", "grasps": [...]}` as `query --json` does (with
    /// `"generation"`, `"store_id"` and each grasp's `"grasp_id"` null: no store is involved), plus
    /// `"placements"` (how many matching ranked), `"candidates"` (how many were finished) and
    /// `"reasons"` (why there is no stable grasp, and how each candidate ended) and `"timings"`
    /// (seconds per stage: `load`, `descriptors`, `hand_patch`, `matching`,
    /// `final_configuration`; and `candidates`).
    #[arg(long)]
    json: bool,
    /// m: object vertices sampled for descriptors (paper: 1000).
    #[arg(long, default_value_t = BuildParameters::default().sampling.samples)]
    samples: u32,
    /// Seed of the deterministic samplers (object vertices and palm neighbourhood).
    #[arg(long, default_value_t = BuildParameters::default().sampling.seed)]
    seed: u64,
    /// How many top-ranked placements go through the final configuration (paper: 50).
    #[arg(long, default_value_t = BuildParameters::default().matching.top_candidates)]
    candidates: u32,
    /// ΔS: prune object patches whose shape index differs from the hand's by more.
    #[arg(long, default_value_t = BuildParameters::default().matching.shape_index_tolerance)]
    shape_index_tolerance: f64,
    /// Coulomb friction coefficient μ.
    #[arg(long, default_value_t = BuildParameters::default().stability.friction)]
    mu: f64,
    /// Edges of the linearised friction cone.
    #[arg(long, default_value_t = BuildParameters::default().stability.cone_edges)]
    cone_edges: u32,
    /// Contact distance (m): object points within this radial distance of a hand body are
    /// contacts (default 1 mm, where the closed hand touches; the paper's rule is 0.006).
    #[arg(long, default_value_t = BuildParameters::default().stability.contact_distance)]
    contact_distance: f64,
    /// Contact clusters kept per hand link (k-means), which bounds the wrench hull's size.
    #[arg(long, default_value_t = BuildParameters::default().stability.contacts_per_link)]
    contacts_per_link: u32,
    /// Palm neighbourhood: largest translation explored (m).
    #[arg(long, default_value_t = BuildParameters::default().adjustment.palm_translation)]
    palm_translation: f64,
    /// Palm neighbourhood: largest rotation explored (rad), about the matched contact point.
    #[arg(long, default_value_t = BuildParameters::default().adjustment.palm_rotation)]
    palm_rotation: f64,
    /// Palm neighbourhood: how many poses are sampled (plus 16 pure retreats along the normal).
    #[arg(long, default_value_t = BuildParameters::default().adjustment.palm_samples)]
    palm_samples: u32,
}

impl Args {
    /// The build parameters: defaults, with every flag applied; refuses values no stage can use.
    fn parameters(&self) -> anyhow::Result<BuildParameters> {
        let positive = |name: &str, v: f64| {
            anyhow::ensure!(v.is_finite() && v > 0.0, "--{name} {v}: must be positive");
            Ok(())
        };
        let non_negative = |name: &str, v: f64| {
            anyhow::ensure!(v.is_finite() && v >= 0.0, "--{name} {v}: must be ≥ 0");
            Ok(())
        };
        positive("contact-distance", self.contact_distance)?;
        non_negative("mu", self.mu)?;
        non_negative("shape-index-tolerance", self.shape_index_tolerance)?;
        non_negative("palm-translation", self.palm_translation)?;
        non_negative("palm-rotation", self.palm_rotation)?;
        anyhow::ensure!(
            (3..=1024).contains(&self.cone_edges),
            "--cone-edges {}: must be in 3..=1024",
            self.cone_edges
        );
        anyhow::ensure!(self.samples >= 1, "--samples 0: must be ≥ 1");
        // With none, plan said "matching produced no placement to finish" of placements it
        // had been told not to finish.
        anyhow::ensure!(self.candidates >= 1, "--candidates 0: must be ≥ 1");
        anyhow::ensure!(
            self.contacts_per_link >= 1,
            "--contacts-per-link 0: must be ≥ 1"
        );
        let d = BuildParameters::default();
        Ok(BuildParameters {
            sampling: SamplingParams {
                samples: self.samples,
                seed: self.seed,
            },
            matching: MatchingParams {
                top_candidates: self.candidates,
                shape_index_tolerance: self.shape_index_tolerance,
                ..d.matching
            },
            stability: StabilityParams {
                friction: self.mu,
                cone_edges: self.cone_edges,
                contact_distance: self.contact_distance,
                contacts_per_link: self.contacts_per_link,
            },
            adjustment: AdjustmentParams {
                seed: self.seed,
                palm_translation: self.palm_translation,
                palm_rotation: self.palm_rotation,
                palm_samples: self.palm_samples,
                ..d.adjustment
            },
            ..d
        })
    }
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let params = args.parameters()?;
    let load = args.input.scale.load_options()?;
    let report =
        graspdb_app::plan::plan(&args.input.mesh, &load, &args.hand, &args.preshape, &params)?;
    let (object, plan) = (&report.inputs.object, &report.result);
    let model = &report.inputs.hand.model;
    for r in &plan.reasons {
        eprintln!("{r}");
    }
    let stable = plan.grasps.iter().filter(|g| g.is_stable()).count();
    eprintln!(
        "{}: {} placements, {} penetration-free grasps, {stable} stable",
        object.name,
        plan.placements.len(),
        plan.grasps.len()
    );
    let out = GraspsJson {
        object: object.name.clone(),
        object_scale: object.prepared.object_scale,
        hand: model.name.clone(),
        // No store: no generation, no store identity, no wire grasp ids (schema::json).
        generation: None,
        store_id: None,
        frame_id: object.name.clone(),
        hand_base_link: model.root.clone(),
        grasps: plan
            .grasps
            .iter()
            .take(args.k)
            .enumerate()
            .map(|(i, g)| GraspJson::from_grasp(i, g, model))
            .collect(),
    };
    if args.json {
        let mut v = serde_json::to_value(&out)?;
        if let Some(map) = v.as_object_mut() {
            map.insert("placements".into(), plan.placements.len().into());
            map.insert("candidates".into(), report.candidates.into());
            map.insert("reasons".into(), plan.reasons.clone().into());
            map.insert("timings".into(), serde_json::to_value(plan.timings)?);
        }
        crate::out::print_json_line(&v)?;
    } else {
        crate::table::print_grasps(&out, &plan.reasons)?;
    }
    Ok(ExitCode::SUCCESS)
}
