//! `graspdb query`: ranked grasps of one object, from the store (default) or from the running
//! query server (`--via-service`), as text or as the JSON of design.md.
//!
//! The store path is `graspdb_app::lookup` (one object, the default-hand and damage rules, the
//! index's rank order); the service ranks with the same index. Contacts and `bodies` are the
//! stored record's, moved into the world frame when `--object-pose` is given. Through the
//! service, the pose, joints, Ds, ε and stable flag are the f32 of the shared-memory reply, and
//! the contacts and bodies are joined from the store by the reply's `grasp_id` (protocol
//! version 3), for the same store (the reply's `store_id`) and generation only: a server of
//! another store is refused, even at the same generation number.

use crate::store_args::StoreDir;
use anyhow::{bail, Context};
use graspdb_app::json::GraspJson;
use graspdb_app::lookup::{self, Filter, ObjectGrasps};
use graspdb_app::service;
use graspdb_client::{ClientOptions, QueryClient};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::process::ExitCode;
use std::time::Duration;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Text,
    Json,
    Moveit,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SortBy {
    /// The rank order: stable first, then ε descending, then Ds ascending.
    Quality,
    /// Ds ascending (the placement ranking of the paper).
    Dissimilarity,
}

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    store: StoreDir,
    /// Object name (the mesh file's stem); an unknown name lists the close ones.
    #[arg(long)]
    object: String,
    /// A stored hand's name, or a hand file whose hand is stored (default: the store's first
    /// hand by name).
    #[arg(long, value_name = "NAME|FILE")]
    hand: Option<String>,
    /// Only grasps from this preshape; an unknown name lists the hand's preshapes.
    #[arg(long)]
    preshape: Option<String>,
    /// The N best grasps, in rank order (1–32 through the service).
    #[arg(short = 'k', long = "top", value_name = "N", default_value_t = 10)]
    k: usize,
    /// Only stable grasps (ε > 0).
    #[arg(long)]
    stable_only: bool,
    /// Only grasps with ε at least this.
    #[arg(long, allow_negative_numbers = true)]
    min_epsilon: Option<f64>,
    /// World ← object pose `x,y,z,qx,qy,qz,qw`; poses and bodies are then given in the world.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    object_pose: Option<Vec<f64>>,
    /// Approach-cone axis in the world `x,y,z` (the hand's palmar direction must lie within
    /// `--max-angle-deg` of it).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "max_angle_deg"
    )]
    approach: Option<Vec<f64>>,
    /// Approach-cone half-angle in degrees, in [0, 180].
    #[arg(long, alias = "max-angle", value_name = "DEG", requires = "approach")]
    max_angle_deg: Option<f64>,
    #[arg(long, value_enum, default_value = "quality")]
    sort: SortBy,
    /// Print the JSON of design.md (the same as `--format json`): {"object", "object_scale",
    /// "hand", "grasps": [{"rank", "preshape", "pose", "joints", "dissimilarity", "epsilon",
    /// "stable", "contacts", "bodies"}]}.
    #[arg(long)]
    json: bool,
    /// Output: `text`, `json` (design.md's), or `moveit` (a JSON list shaped like
    /// `moveit_msgs/Grasp`, docs/moveit_grasp.schema.json).
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// Ask the running query server instead of reading the store.
    #[arg(long)]
    via_service: bool,
    /// Service name, with --via-service.
    #[arg(long, default_value = graspdb_client::service::DEFAULT_SERVICE, requires = "via_service")]
    service: String,
    /// With --via-service: send the query this many times and print the last reply (a load
    /// generator for smoke tests).
    #[arg(long, default_value_t = 1, requires = "via_service")]
    repeat: u64,
    /// With --via-service: give up on a reply after this many milliseconds.
    #[arg(long, default_value_t = 2000, requires = "via_service", value_parser = clap::value_parser!(u64).range(1..))]
    timeout_ms: u64,
}

impl Args {
    fn filter(&self) -> anyhow::Result<Filter> {
        // Every comparison with NaN is false, so `--min-epsilon nan` filtered nothing while
        // looking like a filter.
        if self.min_epsilon.is_some_and(f64::is_nan) {
            bail!("--min-epsilon: not a number (NaN)");
        }
        let object_pose = match &self.object_pose {
            None => Isometry3::identity(),
            Some(p) => {
                let [x, y, z, qx, qy, qz, qw] = p[..] else {
                    bail!("--object-pose needs 7 numbers x,y,z,qx,qy,qz,qw");
                };
                let q = Quaternion::new(qw, qx, qy, qz);
                if !p.iter().all(|v| v.is_finite()) || (q.norm() - 1.0).abs() > 1e-3 {
                    bail!("--object-pose: not finite, or the quaternion is not unit");
                }
                Isometry3::from_parts(
                    Translation3::new(x, y, z),
                    UnitQuaternion::from_quaternion(q),
                )
            }
        };
        let approach = match (&self.approach, self.max_angle_deg) {
            (Some(a), Some(deg)) => {
                let [x, y, z] = a[..] else {
                    bail!("--approach needs 3 numbers x,y,z");
                };
                let v = Vector3::new(x, y, z);
                if !v.iter().all(|c| c.is_finite()) || v.norm() < 1e-9 {
                    bail!("--approach: not finite or zero");
                }
                if !(0.0..=180.0).contains(&deg) {
                    bail!("--max-angle-deg: must be in [0, 180] degrees");
                }
                Some((v.normalize(), deg.to_radians()))
            }
            _ => None,
        };
        Ok(Filter {
            preshape: self.preshape.clone(),
            stable_only: self.stable_only,
            min_epsilon: self.min_epsilon,
            object_pose,
            approach,
        })
    }
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    // Flags are checked before the store is opened: a bad flag is the user's first problem.
    let filter = args.filter()?;
    let store = lookup::open_store(&args.store.dir)?;
    let og = lookup::object_grasps(&store, &args.object, args.hand.as_deref())?;
    for d in &og.damaged_elsewhere {
        eprintln!(
            "graspdb query: warning: grasps of ({}, {}) are damaged and not served: {}",
            d.object, d.hand, d.reason
        );
    }
    for d in &og.damaged_objects {
        eprintln!(
            "graspdb query: warning: object {:?} is damaged and not served: {}",
            d.name, d.reason
        );
    }
    let world = args.object_pose.as_ref().map(|_| &filter.object_pose);
    let grasps = if args.via_service {
        if args.sort == SortBy::Dissimilarity {
            bail!(
                "--sort dissimilarity is not available through the service (it ranks by quality)"
            );
        }
        via_service(&args, &filter, &og)?
    } else {
        let mut ranked = lookup::rank(&og, &filter)?;
        if args.sort == SortBy::Dissimilarity {
            ranked.sort_by(|a, b| {
                og.grasps[a.source]
                    .dissimilarity
                    .total_cmp(&og.grasps[b.source].dissimilarity)
            });
        }
        ranked
            .into_iter()
            .take(args.k)
            .enumerate()
            .map(|(rank, r)| {
                let mut j = lookup::grasp_json(rank, &og.grasps[r.source], &og.hand, world);
                j.grasp_id = Some(r.grasp_id);
                j.approach = Some(r.approach);
                j
            })
            .collect()
    };
    let out = lookup::grasps_json(&og, world.is_some(), grasps);
    if args.format == Format::Moveit {
        let hand = &og.hand;
        // The stored hand is read as stored (a store built before the self-penetration check
        // still answers): only the preshapes' joint values are needed here.
        let kin = graspdb_builder::hand::kinematics::HandKinematics::resolve(hand)
            .with_context(|| format!("hand `{}`", hand.name))?;
        let names: Vec<String> = hand.joints.iter().map(|j| j.name.clone()).collect();
        let moveit = graspdb_app::moveit::moveit_grasps(&out, &names, &|p| kin.preshape(p).ok());
        crate::out::print_json(&moveit)?;
    } else if args.json || args.format == Format::Json {
        crate::out::print_json(&out)?;
    } else {
        crate::table::print_grasps(&out, &og.reasons)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Asks the service and joins its reply with the stored records (`graspdb_app::service`).
fn via_service(args: &Args, filter: &Filter, og: &ObjectGrasps) -> anyhow::Result<Vec<GraspJson>> {
    let mut req = service::request(og, filter, args.k)?;
    let mut client = QueryClient::connect_with(
        &args.service,
        ClientOptions {
            timeout: Duration::from_millis(args.timeout_ms),
            ..ClientOptions::default()
        },
    )
    .context("connecting to the query service")?;
    for i in 1..args.repeat {
        req.request_id = i;
        client.query(&req).context("querying the service")?;
    }
    req.request_id = args.repeat;
    let reply = client.query(&req).context("querying the service")?;
    let world = args.object_pose.as_ref().map(|_| &filter.object_pose);
    service::join_reply(og, &reply, world).map_err(|e| match e {
        service::ServiceFailure::UnknownId { .. } => e.into(),
        _ => anyhow::anyhow!(
            "{e} (service {}, store {})",
            args.service,
            args.store.dir.display()
        ),
    })
}
