//! `graspdb query`: ranked grasps of one object, from the store (default) or from the running
//! query server (`--via-service`), as text or as the JSON of design.md.
//!
//! Both paths rank with the same index (`graspdb_query::index`): stable first, ε descending,
//! Ds ascending. Through the service the values are the f32 of the shared-memory reply, and the
//! reply carries no contact points (only their count), so `contacts` is empty there; `bodies`
//! are recomputed from the joint values by the hand model's forward kinematics on both paths.

use anyhow::{bail, Context};
use graspdb_query::index::{GraspIndex, Query};
use graspdb_query::source::input_from_store;
use graspdb_query::{ClientOptions, QueryClient};
use graspdb_schema::hand::HandModel;
use graspdb_schema::ipc::{self, QueryRequest, Status, FLAG_APPROACH_CONE, FLAG_STABLE_ONLY};
use graspdb_store::Store;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SortBy {
    /// Stable first, then ε descending, then Ds ascending.
    Quality,
    /// Ds ascending (the placement ranking of the paper).
    Dissimilarity,
}

#[derive(clap::Args)]
pub struct Args {
    /// The store directory.
    #[arg(long)]
    store: PathBuf,
    /// Object name (the mesh file's stem).
    #[arg(long)]
    object: String,
    /// Hand name (default: the store's first hand by name).
    #[arg(long)]
    hand: Option<String>,
    /// Only grasps from this preshape.
    #[arg(long)]
    preshape: Option<String>,
    /// How many grasps (1–32 through the service).
    #[arg(short = 'k', default_value_t = 10)]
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
    /// `--max-angle` of it).
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        requires = "max_angle"
    )]
    approach: Option<Vec<f64>>,
    /// Approach-cone half-angle in degrees.
    #[arg(long, requires = "approach")]
    max_angle: Option<f64>,
    #[arg(long, value_enum, default_value = "quality")]
    sort: SortBy,
    /// Print the JSON of design.md.
    #[arg(long)]
    json: bool,
    /// Ask the running query server instead of reading the store.
    #[arg(long)]
    via_service: bool,
    /// Service name, with --via-service.
    #[arg(long, default_value = graspdb_query::service::DEFAULT_SERVICE, requires = "via_service")]
    service: String,
    /// With --via-service: send the query this many times and print the last reply (a load
    /// generator for smoke tests).
    #[arg(long, default_value_t = 1, requires = "via_service")]
    repeat: u64,
    /// With --via-service: give up on a reply after this many milliseconds.
    #[arg(long, default_value_t = 2000, requires = "via_service")]
    timeout_ms: u64,
}

/// One grasp as both paths report it.
struct Row {
    preshape: String,
    /// World ← hand (or object ← hand without --object-pose).
    pose: Isometry3<f64>,
    joints: Vec<f64>,
    dissimilarity: f64,
    epsilon: f64,
    stable: bool,
    contacts: Vec<Value>,
    contact_count: u32,
}

fn object_pose(args: &Args) -> anyhow::Result<Isometry3<f64>> {
    let Some(p) = &args.object_pose else {
        return Ok(Isometry3::identity());
    };
    let [x, y, z, qx, qy, qz, qw] = p[..] else {
        bail!("--object-pose needs 7 numbers x,y,z,qx,qy,qz,qw");
    };
    let q = Quaternion::new(qw, qx, qy, qz);
    if !p.iter().all(|v| v.is_finite()) || (q.norm() - 1.0).abs() > 1e-3 {
        bail!("--object-pose: not finite, or the quaternion is not unit");
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(q),
    ))
}

fn approach(args: &Args) -> anyhow::Result<Option<(Vector3<f64>, f64)>> {
    match (&args.approach, args.max_angle) {
        (Some(a), Some(deg)) => {
            let [x, y, z] = a[..] else {
                bail!("--approach needs 3 numbers x,y,z");
            };
            let v = Vector3::new(x, y, z);
            if !v.iter().all(|c| c.is_finite()) || v.norm() < 1e-9 {
                bail!("--approach: not finite or zero");
            }
            if !(0.0..=180.0).contains(&deg) {
                bail!("--max-angle: must be in [0, 180] degrees");
            }
            Ok(Some((v.normalize(), deg.to_radians())))
        }
        _ => Ok(None),
    }
}

fn iso_json(p: &Isometry3<f64>) -> Value {
    let t = p.translation.vector;
    let q = p.rotation.coords;
    json!({"translation": [t.x, t.y, t.z], "rotation": [q.x, q.y, q.z, q.w]})
}

/// Every superellipsoid of the hand posed by `joints`, in the frame of `base` (frame ← hand
/// root). Joint values are taken as stored (couplings already applied).
fn bodies(hand: &HandModel, joints: &[f64], base: &Isometry3<f64>) -> Vec<Value> {
    let to_iso = |p: &graspdb_schema::Pose| {
        let [x, y, z, w] = p.rotation;
        Isometry3::from_parts(
            Translation3::new(p.translation[0], p.translation[1], p.translation[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    };
    // root ← link for every link reachable from the root (the tree is walked breadth first).
    let mut link_pose: Vec<Option<Isometry3<f64>>> = vec![None; hand.links.len()];
    let index_of = |name: &str| hand.links.iter().position(|l| l.name == name);
    if let Some(r) = index_of(&hand.root) {
        link_pose[r] = Some(Isometry3::identity());
    }
    for _ in 0..hand.joints.len() {
        let mut changed = false;
        for (ji, j) in hand.joints.iter().enumerate() {
            let (Some(pi), Some(ci)) = (index_of(&j.parent), index_of(&j.child)) else {
                continue;
            };
            if link_pose[ci].is_some() {
                continue;
            }
            let Some(parent) = link_pose[pi] else {
                continue;
            };
            let axis = Vector3::new(j.axis[0], j.axis[1], j.axis[2]);
            let Some(axis) = nalgebra::Unit::try_new(axis, 1e-12) else {
                continue;
            };
            let q = joints.get(ji).copied().unwrap_or(0.0);
            let rot = UnitQuaternion::from_axis_angle(&axis, q);
            link_pose[ci] = Some(
                parent * to_iso(&j.origin) * Isometry3::from_parts(Translation3::identity(), rot),
            );
            changed = true;
        }
        if !changed {
            break;
        }
    }
    let mut out = Vec::new();
    for (li, link) in hand.links.iter().enumerate() {
        let Some(lp) = link_pose[li] else { continue };
        for b in &link.bodies {
            out.push(json!({
                "link": link.name,
                "pose": iso_json(&(base * lp * to_iso(&b.pose))),
                "semi_axes": b.semi_axes,
                "exponents": b.exponents,
            }));
        }
    }
    out
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let store = match Store::open(&args.store) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("graspdb query: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let pose = object_pose(&args)?;
    let cone = approach(&args)?;
    let object = store
        .object(&args.object)
        .with_context(|| format!("reading object `{}`", args.object))?;
    let Some(object) = object else {
        eprintln!(
            "graspdb query: no object `{}` in {}",
            args.object,
            args.store.display()
        );
        return Ok(ExitCode::from(1));
    };
    let mut hands = store.hands().context("reading the hands")?;
    hands.sort_by(|a, b| a.name.cmp(&b.name));
    let hand = match &args.hand {
        Some(h) => hands.iter().find(|x| &x.name == h),
        None => hands.first(),
    };
    let Some(hand) = hand.cloned() else {
        eprintln!(
            "graspdb query: no hand {} in the store",
            args.hand.as_deref().unwrap_or("at all")
        );
        return Ok(ExitCode::from(1));
    };
    let rows = if args.via_service {
        if args.sort == SortBy::Dissimilarity {
            bail!(
                "--sort dissimilarity is not available through the service (it ranks by quality)"
            );
        }
        match via_service(&args, &hand, &pose, cone)? {
            Ok(rows) => rows,
            Err(code) => return Ok(code),
        }
    } else {
        from_store(&store, &args, &hand, &pose, cone)?
    };
    print_rows(
        &args,
        &object.name,
        object.object_scale,
        &hand,
        &pose,
        &rows,
    )?;
    Ok(ExitCode::SUCCESS)
}

fn from_store(
    store: &Store,
    args: &Args,
    hand: &HandModel,
    pose: &Isometry3<f64>,
    cone: Option<(Vector3<f64>, f64)>,
) -> anyhow::Result<Vec<Row>> {
    let input = input_from_store(store).context("reading the grasps")?;
    let set = input
        .sets
        .iter()
        .find(|s| s.object == args.object && s.hand == hand.name)
        .map(|s| s.grasps.clone())
        .unwrap_or_default();
    let index = GraspIndex::build(input).context("indexing the store")?;
    let q = Query {
        object: &args.object,
        hand: Some(&hand.name),
        preshape: args.preshape.as_deref(),
        stable_only: args.stable_only,
        min_epsilon: args.min_epsilon.unwrap_or(f64::NEG_INFINITY),
        object_pose: *pose,
        approach: cone,
    };
    let sel = match index.select(&q) {
        Ok(s) => s,
        Err(graspdb_query::index::LookupError::UnknownHand) => return Ok(Vec::new()),
        Err(e) => bail!("{e}"),
    };
    let mut entries: Vec<_> = sel.iter().collect();
    if args.sort == SortBy::Dissimilarity {
        entries.sort_by(|a, b| a.dissimilarity.total_cmp(&b.dissimilarity));
    }
    let rot = pose.rotation;
    Ok(entries
        .into_iter()
        .take(args.k)
        .map(|e| {
            let g = set.get(e.source as usize);
            let contacts = g
                .map(|g| {
                    g.contacts
                        .iter()
                        .map(|c| {
                            let p = pose * nalgebra::Point3::from(c.point);
                            let n = rot * Vector3::from(c.normal);
                            let link = hand.links.get(c.link as usize).map(|l| l.name.clone());
                            json!({"point": [p.x, p.y, p.z], "normal": [n.x, n.y, n.z], "link": link})
                        })
                        .collect()
                })
                .unwrap_or_default();
            Row {
                preshape: sel
                    .hand()
                    .preshapes
                    .get(e.preshape as usize)
                    .cloned()
                    .unwrap_or_default(),
                pose: sel.world_pose(e),
                joints: sel.joints(e).to_vec(),
                dissimilarity: e.dissimilarity,
                epsilon: e.epsilon,
                stable: e.stable,
                contacts,
                contact_count: e.contact_count,
            }
        })
        .collect())
}

fn via_service(
    args: &Args,
    hand: &HandModel,
    pose: &Isometry3<f64>,
    cone: Option<(Vector3<f64>, f64)>,
) -> anyhow::Result<Result<Vec<Row>, ExitCode>> {
    if args.k == 0 || args.k > ipc::MAX_K {
        bail!("-k must be in 1..={} through the service", ipc::MAX_K);
    }
    let mut req = QueryRequest::new(1, &args.object, args.k as u32).with_context(|| {
        format!(
            "object name `{}` is longer than {} bytes",
            args.object,
            ipc::NAME_LEN - 1
        )
    })?;
    req.hand = ipc::write_name(&hand.name).context("hand name too long")?;
    if let Some(p) = &args.preshape {
        req.preshape = ipc::write_name(p).context("preshape name too long")?;
    }
    if args.stable_only {
        req.flags |= FLAG_STABLE_ONLY;
    }
    if let Some(m) = args.min_epsilon {
        req.min_epsilon = m as f32;
    }
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    req.object_translation = [t.x as f32, t.y as f32, t.z as f32];
    req.object_rotation = [q.x as f32, q.y as f32, q.z as f32, q.w as f32];
    if let Some((axis, angle)) = cone {
        req.flags |= FLAG_APPROACH_CONE;
        req.approach_axis = [axis.x as f32, axis.y as f32, axis.z as f32];
        req.approach_max_angle = angle as f32;
    }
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
    match reply.status() {
        Some(Status::Ok) => {}
        other => {
            let what = other.map_or("unknown status", |s| s.as_str());
            let detail = ipc::RequestError::from_code(reply.detail)
                .map(|e| format!(": {e}"))
                .unwrap_or_default();
            eprintln!("graspdb query: the service answered {what}{detail}");
            return Ok(Err(ExitCode::from(1)));
        }
    }
    let n = reply.joint_count;
    Ok(Ok(reply
        .grasps()
        .iter()
        .map(|g| {
            let [x, y, z, w] = g.rotation.map(|c| c as f64);
            Row {
                preshape: g.preshape_name().unwrap_or("").to_string(),
                pose: Isometry3::from_parts(
                    Translation3::new(
                        g.translation[0] as f64,
                        g.translation[1] as f64,
                        g.translation[2] as f64,
                    ),
                    UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
                ),
                joints: g.joints(n).iter().map(|&v| v as f64).collect(),
                dissimilarity: g.dissimilarity as f64,
                epsilon: g.epsilon as f64,
                stable: g.stable != 0,
                contacts: Vec::new(),
                contact_count: g.contact_count,
            }
        })
        .collect()))
}

fn print_rows(
    args: &Args,
    object: &str,
    scale: f64,
    hand: &HandModel,
    _object_pose: &Isometry3<f64>,
    rows: &[Row],
) -> anyhow::Result<()> {
    if args.json {
        let grasps: Vec<Value> = rows
            .iter()
            .enumerate()
            .map(|(rank, r)| {
                let joints: serde_json::Map<String, Value> = hand
                    .joints
                    .iter()
                    .zip(&r.joints)
                    .map(|(j, v)| (j.name.clone(), json!(v)))
                    .collect();
                json!({
                    "rank": rank,
                    "preshape": r.preshape,
                    "pose": iso_json(&r.pose),
                    "joints": joints,
                    "dissimilarity": r.dissimilarity,
                    "epsilon": r.epsilon,
                    "stable": r.stable,
                    "contact_count": r.contact_count,
                    "contacts": r.contacts,
                    "bodies": bodies(hand, &r.joints, &r.pose),
                })
            })
            .collect();
        let out =
            json!({"object": object, "object_scale": scale, "hand": hand.name, "grasps": grasps});
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{object} (scale {scale}) with {}: {} grasps",
            hand.name,
            rows.len()
        );
        println!("rank  preshape        stable  epsilon     Ds          x        y        z");
        for (rank, r) in rows.iter().enumerate() {
            let t = r.pose.translation.vector;
            println!(
                "{rank:<5} {:<15} {:<7} {:<11.6} {:<11.5} {:>8.4} {:>8.4} {:>8.4}",
                r.preshape, r.stable, r.epsilon, r.dissimilarity, t.x, t.y, t.z
            );
        }
    }
    Ok(())
}
