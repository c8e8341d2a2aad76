//! `graspdb quality`: the Ferrari–Canny ε (L1 by default, L∞ with `--metric linf`) of contacts
//! given in a JSON file.
//!
//! Defaults, chosen because the file holds only contacts and no object: the torque centre is
//! the centroid of the contact points, and the torque scale is the largest distance of a
//! contact point from that centre (the pipeline uses the object's centroid and its largest
//! vertex distance from it instead, as GraspIt does; pass `--centre` and `--torque-scale` to
//! reproduce those).

use crate::out::outln;
use anyhow::{bail, Context};
use graspdb_builder::budget::MemoryBudget;
use graspdb_builder::stability::{grasp_quality_within, FrictionModel, QualityMetric};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// A JSON file holding an array of contacts `[{"point": [x,y,z], "normal": [x,y,z]}, ...]`;
    /// the normal is the object's outward normal (the contact force pushes inward). At most 64
    /// contacts.
    #[arg(long, value_name = "FILE")]
    contacts: PathBuf,
    /// Coulomb friction coefficient μ.
    #[arg(long, default_value_t = 0.5)]
    mu: f64,
    /// Edges of the linearised friction cone (at most 32).
    #[arg(long, default_value_t = 8)]
    edges: u32,
    /// Torque scale ρ (m): torques are divided by it. Default: the largest distance of a
    /// contact from the centre.
    #[arg(long)]
    torque_scale: Option<f64>,
    /// Torque centre `x,y,z` (m). Default: the centroid of the contact points.
    #[arg(long, allow_hyphen_values = true)]
    centre: Option<String>,
    /// Print one JSON object `{"epsilon", "stable", "metric", "contacts", "mu", "edges",
    /// "torque_scale", "centre"}`.
    #[arg(long)]
    json: bool,
    /// Which Ferrari–Canny ε: `l1` (hull of the union of the primitive wrenches, normal forces
    /// summing to 1, the pipeline's) or `linf` (hull of their Minkowski sum over contacts, every
    /// normal force 1; grows quickly with the number of contacts).
    #[arg(long, value_enum, default_value = "l1")]
    metric: Metric,
}

/// Most contacts `quality` takes, for either metric (the pipeline clusters contacts per link,
/// so a grasp has a few tens at most).
pub const MAX_CONTACTS: usize = 64;

/// Most friction-cone edges (the pipeline uses 8).
pub const MAX_EDGES: u32 = 32;

/// The ε variant (the flag's values; [`QualityMetric`] is what they select).
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Metric {
    L1,
    Linf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactIn {
    point: [f64; 3],
    normal: [f64; 3],
}

#[derive(Serialize)]
struct QualityOut {
    epsilon: f64,
    stable: bool,
    metric: &'static str,
    contacts: usize,
    mu: f64,
    edges: u32,
    torque_scale: f64,
    centre: [f64; 3],
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let text = match std::fs::read_to_string(&args.contacts) {
        Ok(t) => t,
        // The help used to say "JSON array of contacts", and users passed the array itself.
        Err(e)
            if args
                .contacts
                .to_string_lossy()
                .trim_start()
                .starts_with('[') =>
        {
            bail!(
                "--contacts takes a file, not the JSON itself: write the array to a file and \
                 pass its path (cannot read {:?}: {e})",
                args.contacts.display().to_string()
            )
        }
        Err(e) => {
            return Err(e).with_context(|| format!("cannot read {}", args.contacts.display()))
        }
    };
    let parsed: Vec<ContactIn> = serde_json::from_str(&text).with_context(|| {
        format!(
            "{}: expected a JSON array of {{\"point\": [x,y,z], \"normal\": [x,y,z]}}",
            args.contacts.display()
        )
    })?;
    let contacts: Vec<(Point3<f64>, Vector3<f64>)> = parsed
        .iter()
        .map(|c| (Point3::from(c.point), Vector3::from(c.normal)))
        .collect();
    if contacts.is_empty() {
        bail!("{}: no contacts", args.contacts.display());
    }
    // Both ε are 6-D convex hulls of contacts × edges wrenches, and their cost grows steeply
    // with them (2000 contacts ran for over 90 s): refuse before any of it is built.
    if contacts.len() > MAX_CONTACTS {
        bail!(
            "{}: {} contacts, more than the {MAX_CONTACTS} `quality` evaluates (the 6-D hull \
             grows steeply with them); cluster nearby contacts first, as the pipeline does per \
             link",
            args.contacts.display(),
            contacts.len()
        );
    }
    // Fewer than 3 edges are the stability model's to refuse (fine without friction).
    if args.edges > MAX_EDGES {
        bail!(
            "--edges {}: more than the {MAX_EDGES} friction-cone edges `quality` evaluates",
            args.edges
        );
    }
    let centre = match &args.centre {
        Some(text) => {
            let v: Result<Vec<f64>, _> = text.split(',').map(|s| s.trim().parse::<f64>()).collect();
            match v.as_deref() {
                Ok([x, y, z]) if x.is_finite() && y.is_finite() && z.is_finite() => {
                    Point3::new(*x, *y, *z)
                }
                _ => bail!("--centre {text:?}: expected three finite numbers x,y,z"),
            }
        }
        None => Point3::from(
            contacts
                .iter()
                .fold(Vector3::zeros(), |acc, (p, _)| acc + p.coords)
                / contacts.len() as f64,
        ),
    };
    let torque_scale = match args.torque_scale {
        Some(r) => r,
        None => {
            let r = contacts
                .iter()
                .map(|(p, _)| (p - centre).norm())
                .fold(0.0, f64::max);
            if !(r.is_finite() && r > 0.0) {
                bail!(
                    "{}: cannot derive a torque scale (all contacts at the centre, or not \
                     finite); pass --torque-scale",
                    args.contacts.display()
                );
            }
            r
        }
    };
    let model = FrictionModel {
        mu: args.mu,
        edges: args.edges,
        torque_scale,
        centre,
    };
    let budget = MemoryBudget::default();
    let metric = match args.metric {
        Metric::L1 => QualityMetric::L1,
        Metric::Linf => QualityMetric::Linf,
    };
    let q = grasp_quality_within(&contacts, &model, metric, &budget)
        .with_context(|| format!("{}", args.contacts.display()))?;
    let out = QualityOut {
        epsilon: q.epsilon,
        stable: q.stable,
        metric: metric.name(),
        contacts: contacts.len(),
        mu: args.mu,
        edges: args.edges,
        torque_scale,
        centre: [centre.x, centre.y, centre.z],
    };
    if args.json {
        outln!("{}", serde_json::to_string(&out)?)?;
    } else {
        outln!(
            "epsilon ({}) {:.6}  {}  ({} contacts, mu {}, {} edges, torque scale {} m, centre [{}, {}, {}])",
            out.metric,
            out.epsilon,
            if out.stable { "stable" } else { "not stable" },
            out.contacts,
            out.mu,
            out.edges,
            out.torque_scale,
            out.centre[0],
            out.centre[1],
            out.centre[2]
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
