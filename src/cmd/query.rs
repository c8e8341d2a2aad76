//! `graspdb query`: ranked grasps of one object, from the store (default) or from the running
//! query server (`--via-service`), as text or as the JSON of design.md.
//!
//! Both paths rank with the same index (`graspdb_query::index`): stable first, ε descending,
//! Ds ascending, and print `schema::json::GraspsJson`. Contacts and `bodies` are the stored
//! record's (the superellipsoid poses the builder computed), moved into the world frame when
//! `--object-pose` is given. Through the service, the pose, joints, Ds, ε and stable flag are the
//! f32 of the shared-memory reply, and the contacts and bodies are joined from the store by the
//! reply's `grasp_id` (protocol version 3), for the same store generation only.

use anyhow::{bail, Context};
use graspdb_client::{ClientOptions, QueryClient};
use graspdb_query::index::{GraspIndex, Query};
use graspdb_query::source::input_from_store;
use graspdb_schema::hand::HandModel;
use graspdb_schema::ipc::{self, QueryRequest, Status, FLAG_APPROACH_CONE, FLAG_STABLE_ONLY};
use graspdb_schema::json::{GraspJson, GraspsJson};
use graspdb_schema::{Grasp, Pose};
use graspdb_store::Store;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::PathBuf;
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
    /// Print the JSON of design.md (the same as `--format json`).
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
    #[arg(long, default_value_t = 2000, requires = "via_service")]
    timeout_ms: u64,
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
    let input = input_from_store(&store).context("reading the grasps")?;
    if let Some(d) = input
        .damaged
        .iter()
        .find(|d| d.object == args.object && d.hand == hand.name)
    {
        bail!(
            "the stored grasps of ({}, {}) are damaged and not served: {}; the next \
             `graspdb build` rebuilds them",
            d.object,
            d.hand,
            d.reason
        );
    }
    for d in &input.damaged {
        eprintln!(
            "graspdb query: warning: grasps of ({}, {}) are damaged and not served: {}",
            d.object, d.hand, d.reason
        );
    }
    let stored: Vec<Grasp> = input
        .sets
        .iter()
        .find(|s| s.object == args.object && s.hand == hand.name)
        .map(|s| s.grasps.clone())
        .unwrap_or_default();
    let grasps = if args.via_service {
        if args.sort == SortBy::Dissimilarity {
            bail!(
                "--sort dissimilarity is not available through the service (it ranks by quality)"
            );
        }
        match via_service(&args, &hand, &pose, cone, store.generation(), &stored)? {
            Ok(rows) => rows,
            Err(code) => return Ok(code),
        }
    } else {
        from_store(input, &args, &hand, &pose, cone, &stored)?
    };
    // Through the service the generation is the reply's, which the join checked equals this.
    let frame_id = match args.object_pose {
        Some(_) => "world".to_string(),
        None => object.name.clone(),
    };
    print_grasps(
        &args,
        &hand,
        GraspsJson {
            object: object.name,
            object_scale: object.object_scale,
            hand: hand.name.clone(),
            generation: Some(store.generation()),
            store_id: None,
            frame_id,
            hand_base_link: hand.root.clone(),
            grasps,
        },
    )?;
    Ok(ExitCode::SUCCESS)
}

fn to_iso(p: &Pose) -> Isometry3<f64> {
    let [x, y, z, w] = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation[0], p.translation[1], p.translation[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

fn from_iso(p: &Isometry3<f64>) -> Pose {
    let t = p.translation.vector;
    let q = p.rotation.coords; // [x, y, z, w] storage order
    Pose {
        translation: [t.x, t.y, t.z],
        rotation: [q.x, q.y, q.z, q.w],
    }
}

/// The JSON of a stored grasp, moved from the object frame into the world by `world ← object`
/// when `--object-pose` was given: the grasp pose, every contact (point and normal) and every
/// stored superellipsoid body.
fn stored_json(
    rank: usize,
    grasp: &Grasp,
    hand: &HandModel,
    world: Option<&Isometry3<f64>>,
) -> GraspJson {
    let mut j = GraspJson::from_grasp(rank, grasp, hand);
    // The service's sign convention (w ≥ 0), so both paths print the same quaternion.
    j.pose.rotation = ipc::canonical_quaternion(j.pose.rotation);
    if let Some(w) = world {
        j.pose = from_iso(&(w * to_iso(&j.pose)));
        j.pose.rotation = ipc::canonical_quaternion(j.pose.rotation);
        for c in &mut j.contacts {
            let p = w * Point3::from(c.point);
            let n = w.rotation * Vector3::from(c.normal);
            c.point = [p.x, p.y, p.z];
            c.normal = [n.x, n.y, n.z];
        }
        for b in &mut j.bodies {
            b.pose = from_iso(&(w * to_iso(&b.pose)));
        }
    }
    j
}

fn from_store(
    input: graspdb_query::index::IndexInput,
    args: &Args,
    hand: &HandModel,
    pose: &Isometry3<f64>,
    cone: Option<(Vector3<f64>, f64)>,
    stored: &[Grasp],
) -> anyhow::Result<Vec<GraspJson>> {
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
    let world = args.object_pose.as_ref().map(|_| pose);
    entries
        .into_iter()
        .take(args.k)
        .enumerate()
        .map(|(rank, e)| {
            let g = stored.get(e.source as usize).with_context(|| {
                format!(
                    "the index names grasp {} of ({}, {}), which the store does not hold",
                    e.source, args.object, hand.name
                )
            })?;
            let mut j = stored_json(rank, g, hand, world);
            j.grasp_id = Some(e.grasp_id);
            let a = sel.world_approach(e);
            j.approach = Some([a.x, a.y, a.z]);
            Ok(j)
        })
        .collect()
}

/// Asks the service, then joins each reply grasp with its stored record by `grasp_id` (the
/// reply carries no contacts or bodies). The reply's own values (pose in the world, joints, Ds,
/// ε, stable, preshape) are kept, in f32; contacts and bodies come from the store, moved to the
/// world like the direct path does. The join is refused when the service answered from another
/// generation than the store's current one, or when an id names no grasp of the same preshape.
fn via_service(
    args: &Args,
    hand: &HandModel,
    pose: &Isometry3<f64>,
    cone: Option<(Vector3<f64>, f64)>,
    store_generation: u64,
    stored: &[Grasp],
) -> anyhow::Result<Result<Vec<GraspJson>, ExitCode>> {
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
    if reply.generation != store_generation {
        eprintln!(
            "graspdb query: the service answered from generation {} but {} is at generation \
             {store_generation}, so its contacts and bodies cannot be joined; retry once both \
             serve the same generation",
            reply.generation,
            args.store.display()
        );
        return Ok(Err(ExitCode::from(1)));
    }
    let world = args.object_pose.as_ref().map(|_| pose);
    let n = reply.joint_count;
    let f = |a: &[f32]| a.iter().map(|&v| v as f64).collect::<Vec<f64>>();
    let mut out = Vec::with_capacity(reply.grasps().len());
    for (rank, g) in reply.grasps().iter().enumerate() {
        let preshape = g.preshape_name().unwrap_or("");
        // grasp_id = (preshape index, position among that preshape's stored grasps).
        let (pi, position) = ipc::split_grasp_id(g.grasp_id);
        let record = hand
            .preshapes
            .get(pi as usize)
            .filter(|p| p.name == preshape)
            .and_then(|p| {
                stored
                    .iter()
                    .filter(|r| r.preshape == p.name)
                    .nth(position as usize)
            });
        let Some(record) = record else {
            bail!(
                "the service's grasp {rank} names grasp id {} ({preshape}) of ({}, {}), which \
                 the store's generation {store_generation} does not hold",
                g.grasp_id,
                args.object,
                hand.name
            );
        };
        let mut j = stored_json(rank, record, hand, world);
        let tr = f(&g.translation);
        let rot = f(&g.rotation);
        if let (Ok(translation), Ok(rotation)) = (tr.try_into(), rot.try_into()) {
            j.pose = Pose {
                translation,
                rotation,
            };
        }
        j.joints = hand
            .joints
            .iter()
            .map(|jt| jt.name.clone())
            .zip(f(g.joints(n)))
            .collect();
        j.dissimilarity = g.dissimilarity as f64;
        j.epsilon = g.epsilon as f64;
        j.stable = g.stable != 0;
        j.grasp_id = Some(g.grasp_id);
        j.approach = f(&g.approach).try_into().ok();
        out.push(j);
    }
    Ok(Ok(out))
}

fn print_grasps(args: &Args, hand: &HandModel, out: GraspsJson) -> anyhow::Result<()> {
    if args.format == Format::Moveit {
        let kin = graspdb_builder::hand::kinematics::HandKinematics::new(hand)
            .with_context(|| format!("hand `{}`", hand.name))?;
        let names: Vec<String> = hand.joints.iter().map(|j| j.name.clone()).collect();
        let moveit = graspdb_schema::moveit::moveit_grasps(&out, &names, &|p| kin.preshape(p).ok());
        println!("{}", serde_json::to_string_pretty(&moveit)?);
    } else if args.json || args.format == Format::Json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} (scale {}) with {}: {} grasps",
            out.object,
            out.object_scale,
            out.hand,
            out.grasps.len()
        );
        println!("rank  preshape        stable  epsilon     Ds          x        y        z");
        for g in &out.grasps {
            let [x, y, z] = g.pose.translation;
            println!(
                "{:<5} {:<15} {:<7} {:<11.6} {:<11.5} {x:>8.4} {y:>8.4} {z:>8.4}",
                g.rank, g.preshape, g.stable, g.epsilon, g.dissimilarity
            );
        }
    }
    Ok(())
}
