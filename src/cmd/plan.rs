//! `graspdb plan`: the whole pipeline for one object and one preshape, without a store —
//! matching, the final configuration and stability — printing the grasps as `query` does.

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
    /// Print `{"object", "object_scale", "hand", "grasps": [...]}` as `query --json` does.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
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
    let text = std::fs::read_to_string(&args.hand)
        .with_context(|| format!("cannot read {}", args.hand.display()))?;
    let model = HandModel::from_toml_str(&text, &args.hand.display().to_string())?;
    let kin = HandKinematics::new(&model)?;
    let params = BuildParameters::default();
    let plan = plan_object(&loaded.mesh, &kin, &args.preshape, &params)
        .with_context(|| format!("{}", args.mesh.display()))?;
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
        let out = GraspsJson {
            object,
            object_scale,
            hand: model.name.clone(),
            grasps,
        };
        println!("{}", serde_json::to_string(&out)?);
    } else {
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
