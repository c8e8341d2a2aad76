//! `graspdb plan`: the whole pipeline for one object and one preshape, without a store —
//! matching, the final configuration and stability — printing the grasps as `query` does.
//!
//! Every stage parameter the final configuration depends on is a flag, with the pipeline's
//! default (`BuildParameters::default()`) shown by `--help`. When no stable grasp exists, the
//! first line of the diagnostics (stderr, and stdout in text mode; `"reasons"` in the JSON)
//! says so and why, then one line per outcome with how many candidates ended that way. The
//! exit status is 0 either way: "no stable grasp" is an answer, not a failure.

use anyhow::Context;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::pipeline::plan_object;
use graspdb_schema::json::{GraspJson, GraspsJson};
use graspdb_schema::params::BuildParameters;
use graspdb_schema::HandModel;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Object mesh (OBJ, OFF, PLY, STL).
    #[arg(long)]
    mesh: PathBuf,
    /// Scale the object so its longest bounding-box side is M metres (about the file origin).
    #[arg(long)]
    longest_side: Option<f64>,
    /// Hand model (TOML).
    #[arg(long)]
    hand: PathBuf,
    /// Preshape name, as in the hand file.
    #[arg(long)]
    preshape: String,
    /// How many grasps to print (stable first, then by dissimilarity).
    #[arg(short = 'k', default_value_t = 10)]
    k: usize,
    /// Print `{"object", "object_scale", "hand", "grasps": [...]}` as `query --json` does, plus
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
    /// contacts (paper: 6 mm).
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
        anyhow::ensure!(
            self.contacts_per_link >= 1,
            "--contacts-per-link 0: must be ≥ 1"
        );
        let mut p = BuildParameters::default();
        p.sampling.samples = self.samples;
        p.sampling.seed = self.seed;
        p.adjustment.seed = self.seed;
        p.matching.top_candidates = self.candidates;
        p.matching.shape_index_tolerance = self.shape_index_tolerance;
        p.stability.friction = self.mu;
        p.stability.cone_edges = self.cone_edges;
        p.stability.contact_distance = self.contact_distance;
        p.stability.contacts_per_link = self.contacts_per_link;
        p.adjustment.palm_translation = self.palm_translation;
        p.adjustment.palm_rotation = self.palm_rotation;
        p.adjustment.palm_samples = self.palm_samples;
        Ok(p)
    }
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let params = args.parameters()?;
    let started = std::time::Instant::now();
    let mut loaded = graspdb_builder::mesh::io::load_mesh(&args.mesh)?;
    let object_scale = match args.longest_side {
        Some(m) => {
            anyhow::ensure!(
                m.is_finite() && m > 0.0,
                "--longest-side {m}: must be a positive length"
            );
            graspdb_builder::mesh::scale::scale_to_longest_side(&mut loaded.mesh, m)
        }
        None => 1.0,
    };
    let load = started.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(&args.hand)
        .with_context(|| format!("cannot read {}", args.hand.display()))?;
    let model = HandModel::from_toml_str(&text, &args.hand.display().to_string())?;
    let kin = HandKinematics::new(&model)?;
    let mut plan = plan_object(&loaded.mesh, &kin, &args.preshape, &params)
        .with_context(|| format!("{}", args.mesh.display()))?;
    plan.timings.load = load;
    let object = args
        .mesh
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    for r in &plan.reasons {
        eprintln!("{r}");
    }
    let stable = plan.grasps.iter().filter(|g| g.stable).count();
    eprintln!(
        "{object}: {} placements, {} penetration-free grasps, {stable} stable",
        plan.placements.len(),
        plan.grasps.len()
    );
    let grasps: Vec<GraspJson> = plan
        .grasps
        .iter()
        .take(args.k)
        .enumerate()
        .map(|(i, g)| GraspJson::from_grasp(i, g, &model))
        .collect();
    if args.json {
        let frame_id = object.clone();
        let out = GraspsJson {
            object,
            object_scale,
            hand: model.name.clone(),
            generation: None,
            store_id: None,
            frame_id,
            hand_base_link: model.root.clone(),
            grasps,
        };
        let mut v = serde_json::to_value(&out)?;
        if let Some(map) = v.as_object_mut() {
            map.insert("placements".into(), plan.placements.len().into());
            map.insert(
                "candidates".into(),
                plan.placements
                    .len()
                    .min(params.matching.top_candidates as usize)
                    .into(),
            );
            map.insert("reasons".into(), plan.reasons.clone().into());
            map.insert("timings".into(), serde_json::to_value(plan.timings)?);
        }
        println!("{}", serde_json::to_string(&v)?);
    } else {
        if stable == 0 {
            // Say so on stdout too, not only among the diagnostics.
            match plan.reasons.first() {
                Some(r) => println!("{r}"),
                None => println!("no stable grasp"),
            }
        }
        for g in &grasps {
            println!(
                "#{:<3} {}  eps {:.5}  Ds {:.4}  contacts {}  t [{:.4}, {:.4}, {:.4}]",
                g.rank,
                if g.stable { "stable  " } else { "unstable" },
                g.epsilon,
                g.dissimilarity,
                g.contacts.len(),
                g.pose.translation[0],
                g.pose.translation[1],
                g.pose.translation[2]
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
