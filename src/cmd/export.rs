//! `graspdb export`: the object, the posed hand and the contacts of grasps or placements, as
//! a binary glTF or a coloured PLY scene. Also home of the selection options that `render`
//! shares ([`Selection`]) and of the scene assembly both commands use.

use anyhow::{anyhow, bail, Context};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::matching::match_object;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::{describe_hand_patch, describe_object, plan_with_descriptors};
use graspdb_builder::scene::{glb, palette, ply, ContactMarker, ContactStyle, HandBody, Scene};
use graspdb_schema::hand::HandModel;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::pose::Pose;
use graspdb_schema::{Grasp, HandPlacement};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What to show: an object from a store (with its grasps, or its placements when it has no
/// grasps) or a mesh file, and which grasps.
#[derive(clap::Args, Debug, Clone)]
pub struct Selection {
    /// Grasp store to read the object, its mesh and its grasps from.
    #[arg(long, requires = "object", conflicts_with = "mesh")]
    pub store: Option<PathBuf>,
    /// Object name in the store (the mesh file's stem).
    #[arg(long, requires = "store")]
    pub object: Option<String>,
    /// A mesh file (OBJ, OFF, PLY, STL) to show instead of a store object.
    #[arg(long, required_unless_present = "store")]
    pub mesh: Option<PathBuf>,
    /// With --mesh: scale the mesh so its longest bounding-box side is M metres.
    #[arg(long, requires = "mesh")]
    pub longest_side: Option<f64>,
    /// With --store: a hand name in the store (default: the first hand with grasps for the
    /// object). With --mesh: a hand file, or NAME for data/hands/NAME.toml (default: the SAH,
    /// data/hands/sah.toml, else the copy built into the binary).
    #[arg(long)]
    pub hand: Option<String>,
    /// Only grasps or placements of this preshape. With --mesh the pipeline runs for this
    /// preshape only; the default there is `paper_closed` (the hand's first preshape if it has
    /// none), or every preshape of the hand when --top is given.
    #[arg(long)]
    pub preshape: Option<String>,
    /// Show the grasp of this rank (0 = best; stable first, then ε descending, then Ds
    /// ascending, the order of `graspdb query`). Default 0.
    #[arg(long, conflicts_with = "top")]
    pub rank: Option<usize>,
    /// Show the best N grasps (render: a grid of N tiles).
    #[arg(long)]
    pub top: Option<usize>,
    /// Show the matching placements, by Ds ascending, instead of the final grasps: the hand in
    /// its preshape at the matched pose, no final configuration, no contacts, no ε (the paper's
    /// Fig. 6). With --mesh only matching runs, not the final configuration.
    #[arg(long)]
    pub placements: bool,
    /// With --mesh: how many object vertices to sample and describe (default 1000, the
    /// paper's m). Fewer is quicker and finds fewer placements.
    #[arg(long, requires = "mesh")]
    pub samples: Option<u32>,
    /// With --mesh: show the mesh alone, without running the pipeline.
    #[arg(
        long,
        requires = "mesh",
        conflicts_with_all = ["hand", "preshape", "rank", "top", "placements", "samples"]
    )]
    pub mesh_only: bool,
}

/// One grasp or placement to draw on the object.
#[derive(Debug, Clone)]
pub struct Shown {
    pub rank: usize,
    pub preshape: String,
    /// Object ← hand root.
    pub pose: Isometry3<f64>,
    /// Hand bodies in the hand root frame, when the hand could be posed.
    pub bodies: Option<Vec<HandBody>>,
    pub contacts: Vec<ContactMarker>,
    pub dissimilarity: f64,
    /// ε for grasps; `None` for placements (no final configuration yet).
    pub epsilon: Option<f64>,
    /// Force closure, for grasps; `None` for placements.
    pub stable: Option<bool>,
}

impl Shown {
    /// Caption lines under a tile: rank and preshape, then Ds and ε.
    pub fn caption(&self) -> Vec<String> {
        let mut second = format!("Ds {:.4}", self.dissimilarity);
        if let Some(e) = self.epsilon {
            second.push_str(&format!("  ε {e:.4}"));
        }
        let mut first = format!("#{} {}", self.rank, self.preshape);
        match self.stable {
            Some(true) => first.push_str(" stable"),
            Some(false) => first.push_str(" unstable"),
            None => first.push_str(" placement"),
        }
        vec![first, second]
    }
}

/// The resolved selection: the object mesh and what to draw on it.
#[derive(Debug, Clone)]
pub struct Selected {
    pub object_name: String,
    pub object: SurfaceMesh,
    pub hand: Option<String>,
    pub shown: Vec<Shown>,
    /// `--top` was given: part names carry `rank_R/` even when fewer than two are shown.
    pub ranked: bool,
}

impl Selected {
    /// One scene holding the object and every shown grasp (parts named `rank_R/...` when
    /// more than one is shown).
    pub fn combined_scene(&self) -> Scene {
        let mut scene = self.object_scene();
        let style = self.style();
        let many = self.ranked || self.shown.len() > 1;
        for s in &self.shown {
            let prefix = if many {
                format!("rank_{}/", s.rank)
            } else {
                String::new()
            };
            add_shown(&mut scene, &prefix, s, style);
        }
        scene
    }

    /// One scene per shown grasp (just the object when nothing is shown).
    pub fn scenes(&self) -> Vec<(Scene, Vec<String>)> {
        if self.shown.is_empty() {
            return vec![(self.object_scene(), vec![self.object_name.clone()])];
        }
        let style = self.style();
        self.shown
            .iter()
            .map(|s| {
                let mut scene = self.object_scene();
                add_shown(&mut scene, "", s, style);
                (scene, s.caption())
            })
            .collect()
    }

    fn object_scene(&self) -> Scene {
        let mut scene = Scene::new();
        scene.add(
            self.object_name.clone(),
            self.object.clone(),
            palette::OBJECT,
            Isometry3::identity(),
        );
        scene
    }

    fn style(&self) -> ContactStyle {
        let extent = self
            .object
            .bounding_box()
            .map(|(lo, hi)| (hi - lo).norm())
            .unwrap_or(0.3);
        ContactStyle::for_extent(extent)
    }
}

fn add_shown(scene: &mut Scene, prefix: &str, s: &Shown, style: ContactStyle) {
    if let Some(bodies) = &s.bodies {
        scene.add(
            format!("{prefix}hand"),
            graspdb_builder::scene::hand_body_mesh(bodies),
            palette::HAND,
            s.pose,
        );
    }
    scene.add_contacts(prefix, &s.contacts, style);
}

/// Resolves the selection options into an object mesh and the grasps to show.
pub fn select(sel: &Selection) -> anyhow::Result<Selected> {
    let mut selected = match (&sel.store, &sel.object, &sel.mesh) {
        (Some(store), Some(object), None) => select_from_store(sel, store, object)?,
        (None, _, Some(mesh)) => select_from_mesh(sel, mesh)?,
        _ => bail!("give either --store DIR --object NAME, or --mesh FILE"),
    };
    selected.ranked = sel.top.is_some();
    Ok(selected)
}

fn wanted(sel: &Selection) -> (usize, usize) {
    match (sel.rank, sel.top) {
        (_, Some(n)) => (0, n.max(1)),
        (Some(r), None) => (r, 1),
        (None, None) => (0, 1),
    }
}

/// The preshape `--mesh` plans with when neither `--preshape` nor `--top` is given.
pub const DEFAULT_PRESHAPE: &str = "paper_closed";

/// The hand for `--mesh`: `--hand FILE` (a TOML hand file), `--hand NAME` (the file
/// `data/hands/NAME.toml` under the working directory, else the embedded SAH when NAME is
/// `sah`), or by default `data/hands/sah.toml` when it exists (what `build` uses), else the
/// SAH hand compiled into the binary. Returns the model and where it came from.
pub fn load_hand(hand: Option<&str>) -> anyhow::Result<(HandModel, String)> {
    let from_file = |path: &Path| -> anyhow::Result<(HandModel, String)> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the hand file {}", path.display()))?;
        let origin = path.display().to_string();
        Ok((HandModel::from_toml_str(&text, &origin)?, origin))
    };
    let embedded = || -> anyhow::Result<(HandModel, String)> {
        Ok((
            HandModel::from_toml_str(super::build::SAH_HAND_TOML, super::build::SAH_HAND_ORIGIN)?,
            super::build::SAH_HAND_ORIGIN.to_string(),
        ))
    };
    match hand {
        Some(h) if Path::new(h).is_file() => from_file(Path::new(h)),
        Some(h) => {
            let path = Path::new("data/hands").join(format!("{h}.toml"));
            if path.is_file() {
                from_file(&path)
            } else if h == "sah" {
                embedded()
            } else {
                bail!(
                    "--hand {h:?}: neither a hand file nor a hand in data/hands/ (the built-in \
                     hand is \"sah\")"
                )
            }
        }
        None => {
            let path = Path::new("data/hands/sah.toml");
            if path.is_file() {
                from_file(path)
            } else {
                embedded()
            }
        }
    }
}

/// The order of `graspdb query`: stable first, then ε descending, then Ds ascending.
pub fn query_order(grasps: &mut [Grasp]) {
    grasps.sort_by(|a, b| {
        b.stable
            .cmp(&a.stable)
            .then(b.epsilon.total_cmp(&a.epsilon))
            .then(a.dissimilarity.total_cmp(&b.dissimilarity))
    });
}

/// Runs the pipeline on a mesh file (`pipeline::plan_with_descriptors` per preshape, the
/// object descriptors computed once) and shows its grasps, or with `--placements` only the
/// matching (`matching::match_object`), no final configuration.
fn select_from_mesh(sel: &Selection, path: &Path) -> anyhow::Result<Selected> {
    let loaded = graspdb_builder::mesh::io::load_mesh(path)?;
    let mut mesh = loaded.mesh;
    if let Some(side) = sel.longest_side {
        if !(side.is_finite() && side > 0.0) {
            bail!("--longest-side {side}: must be a positive length in metres");
        }
        graspdb_builder::mesh::scale::scale_to_longest_side(&mut mesh, side);
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "object".into());
    if sel.mesh_only {
        return Ok(Selected {
            object_name: name,
            object: mesh,
            hand: None,
            shown: Vec::new(),
            ranked: false,
        });
    }
    let (model, origin) = load_hand(sel.hand.as_deref())?;
    let kin = HandKinematics::new(&model).with_context(|| format!("hand {origin}"))?;
    let preshapes: Vec<String> = match (&sel.preshape, sel.top) {
        (Some(p), _) => {
            if !model.preshapes.iter().any(|q| &q.name == p) {
                bail!(
                    "hand {:?} ({origin}) has no preshape {p:?} (preshapes: {})",
                    model.name,
                    preshape_names(&model)
                );
            }
            vec![p.clone()]
        }
        (None, Some(_)) => model.preshapes.iter().map(|p| p.name.clone()).collect(),
        (None, None) => {
            if model.preshapes.iter().any(|q| q.name == DEFAULT_PRESHAPE) {
                vec![DEFAULT_PRESHAPE.to_string()]
            } else {
                model
                    .preshapes
                    .first()
                    .map(|p| p.name.clone())
                    .into_iter()
                    .collect()
            }
        }
    };
    if preshapes.is_empty() {
        bail!("hand {:?} ({origin}) has no preshapes", model.name);
    }
    let mut params = BuildParameters::default();
    if let Some(n) = sel.samples {
        if n == 0 {
            bail!("--samples 0: at least one object sample is needed");
        }
        params.sampling.samples = n;
    }
    let descriptors = describe_object(&mesh, &params);
    eprintln!(
        "{name}: hand {} ({origin}), {} of {} sampled patches described",
        model.name,
        descriptors.len(),
        params.sampling.samples
    );
    let mut placements: Vec<(String, HandPlacement)> = Vec::new();
    let mut grasps: Vec<Grasp> = Vec::new();
    for p in &preshapes {
        let (hand_patch, _) = describe_hand_patch(&kin, p, &params)?;
        if sel.placements {
            let matched = match_object(&hand_patch, &descriptors, &params.matching)
                .with_context(|| format!("{}: matching preshape {p:?}", path.display()))?;
            eprintln!("  {p}: {} placements", matched.placements.len());
            placements.extend(matched.placements.into_iter().map(|m| (p.clone(), m)));
        } else {
            let plan = plan_with_descriptors(&mesh, &descriptors, &hand_patch, &kin, p, &params)
                .with_context(|| format!("{}: preshape {p:?}", path.display()))?;
            let stable = plan.grasps.iter().filter(|g| g.stable).count();
            eprintln!(
                "  {p}: {} placements, {} finished ({} penetration-free grasps, {stable} stable)",
                plan.placements.len(),
                (params.matching.top_candidates as usize).min(plan.placements.len()),
                plan.grasps.len()
            );
            if stable == 0 {
                if let Some(r) = plan.reasons.first() {
                    eprintln!("    {r}");
                }
            }
            placements.extend(plan.placements.into_iter().map(|m| (p.clone(), m)));
            grasps.extend(plan.grasps);
        }
    }
    let (first, count) = wanted(sel);
    let shown = if !sel.placements && !grasps.is_empty() {
        query_order(&mut grasps);
        let stable = grasps.iter().filter(|g| g.stable).count();
        eprintln!(
            "{name}: {} placements, {} grasps ({stable} stable) over {} preshape(s); showing \
             grasps by stability, ε, Ds",
            placements.len(),
            grasps.len(),
            preshapes.len()
        );
        shown_grasps(&model, &grasps, first, count, &name)?
    } else {
        if placements.is_empty() {
            eprintln!("{name}: no placement matched; showing the mesh alone");
        } else if !sel.placements {
            eprintln!(
                "{name}: no penetration-free grasp; showing the matching placements by Ds instead"
            );
        } else {
            eprintln!(
                "{name}: {} placements over {} preshape(s); showing them by Ds",
                placements.len(),
                preshapes.len()
            );
        }
        shown_placements(&model, placements, first, count, &name)?
    };
    Ok(Selected {
        object_name: name,
        object: mesh,
        hand: Some(model.name),
        shown,
        ranked: false,
    })
}

fn preshape_names(hand: &HandModel) -> String {
    hand.preshapes
        .iter()
        .map(|q| q.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Grasps already in query order → what to draw, ranks `first..first + count`.
fn shown_grasps(
    hand: &HandModel,
    grasps: &[Grasp],
    first: usize,
    count: usize,
    object: &str,
) -> anyhow::Result<Vec<Shown>> {
    if first >= grasps.len() {
        bail!(
            "--rank {first}: object {object:?} has only {} grasps for hand {:?}",
            grasps.len(),
            hand.name
        );
    }
    let mut shown = Vec::new();
    for (rank, g) in grasps.iter().enumerate().skip(first).take(count) {
        let pose = isometry(&g.pose).with_context(|| format!("grasp of rank {rank}"))?;
        shown.push(Shown {
            rank,
            preshape: g.preshape.clone(),
            pose,
            bodies: grasp_bodies(hand, g, &pose)
                .with_context(|| format!("hand bodies of the grasp of rank {rank}"))?,
            contacts: g
                .contacts
                .iter()
                .map(|c| ContactMarker {
                    point: Point3::from(c.point),
                    normal: Vector3::from(c.normal),
                })
                .collect(),
            dissimilarity: g.dissimilarity,
            epsilon: Some(g.epsilon),
            stable: Some(g.stable),
        });
    }
    Ok(shown)
}

/// Placements (any order) → sorted by Ds, ranks `first..first + count`, the hand in its
/// preshape's joints, no contacts and no ε (no final configuration).
fn shown_placements(
    hand: &HandModel,
    mut placements: Vec<(String, HandPlacement)>,
    first: usize,
    count: usize,
    object: &str,
) -> anyhow::Result<Vec<Shown>> {
    placements.sort_by(|a, b| a.1.dissimilarity.total_cmp(&b.1.dissimilarity));
    if first > 0 && first >= placements.len() {
        bail!(
            "--rank {first}: object {object:?} has only {} placements for hand {:?}",
            placements.len(),
            hand.name
        );
    }
    let mut shown = Vec::new();
    for (rank, (preshape, pl)) in placements.iter().enumerate().skip(first).take(count) {
        let joints = preshape_joints(hand, preshape);
        shown.push(Shown {
            rank,
            preshape: preshape.clone(),
            pose: isometry(&pl.pose).with_context(|| format!("placement of rank {rank}"))?,
            bodies: joints.and_then(|j| hand_bodies(hand, &j)),
            contacts: Vec::new(),
            dissimilarity: pl.dissimilarity,
            epsilon: None,
            stable: None,
        });
    }
    Ok(shown)
}

fn select_from_store(sel: &Selection, dir: &Path, object: &str) -> anyhow::Result<Selected> {
    let store = graspdb_store::Store::open(dir)?;
    let stored = store.object_mesh(object)?.ok_or_else(|| {
        let known: Vec<String> = store
            .objects()
            .map(|o| o.into_iter().map(|o| o.name).collect())
            .unwrap_or_default();
        anyhow!(
            "object {object:?} is not in the store {} (objects: {})",
            dir.display(),
            known.join(", ")
        )
    })?;
    let mesh = SurfaceMesh {
        positions: stored.positions.iter().map(|p| Point3::from(*p)).collect(),
        triangles: stored.triangles,
        normals: stored.normals.iter().map(|n| Vector3::from(*n)).collect(),
    };
    let hands = store.hands()?;
    let hand = match &sel.hand {
        Some(h) => {
            // A hand file may be given: its stem names the hand.
            let name = Path::new(h)
                .file_stem()
                .filter(|_| Path::new(h).is_file())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| h.clone());
            hands
                .iter()
                .find(|m| m.name == name || m.name == *h)
                .ok_or_else(|| {
                    anyhow!(
                        "hand {h:?} is not in the store (hands: {})",
                        hands
                            .iter()
                            .map(|m| m.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?
                .clone()
        }
        None => {
            let mut first = None;
            for m in &hands {
                if !store.grasps(object, &m.name)?.is_empty() {
                    first = Some(m.clone());
                    break;
                }
            }
            match first.or_else(|| hands.first().cloned()) {
                Some(m) => m,
                None => {
                    return Ok(Selected {
                        object_name: object.into(),
                        object: mesh,
                        hand: None,
                        shown: Vec::new(),
                        ranked: false,
                    })
                }
            }
        }
    };
    if let Some(p) = &sel.preshape {
        if !hand.preshapes.iter().any(|q| &q.name == p) {
            bail!(
                "hand {:?} has no preshape {p:?} (preshapes: {})",
                hand.name,
                hand.preshapes
                    .iter()
                    .map(|q| q.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    let (first, count) = wanted(sel);
    let mut grasps: Vec<Grasp> = store
        .grasps(object, &hand.name)?
        .into_iter()
        .filter(|g| sel.preshape.as_ref().is_none_or(|p| &g.preshape == p))
        .collect();
    query_order(&mut grasps);
    let shown = if !sel.placements && !grasps.is_empty() {
        shown_grasps(&hand, &grasps, first, count, object)?
    } else {
        // --placements, or no final grasps: the matching placements (paper Fig. 6), by Ds.
        let preshapes: Vec<String> = match &sel.preshape {
            Some(p) => vec![p.clone()],
            None => hand.preshapes.iter().map(|p| p.name.clone()).collect(),
        };
        let mut placements: Vec<(String, HandPlacement)> = Vec::new();
        for p in &preshapes {
            for pl in store.placements(object, &hand.name, p)? {
                placements.push((p.clone(), pl));
            }
        }
        shown_placements(&hand, placements, first, count, object)?
    };
    Ok(Selected {
        object_name: object.into(),
        object: mesh,
        hand: Some(hand.name),
        shown,
        ranked: false,
    })
}

/// Object ← hand root from a stored pose; an invalid pose is an error, never a panic.
pub fn isometry(pose: &Pose) -> anyhow::Result<Isometry3<f64>> {
    if !pose.is_valid(1e-3) {
        bail!("invalid pose {pose:?} (non-finite or non-unit quaternion)");
    }
    let [x, y, z, w] = pose.rotation;
    let [tx, ty, tz] = pose.translation;
    Ok(Isometry3::from_parts(
        Translation3::new(tx, ty, tz),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    ))
}

/// Joint values of a named preshape, couplings applied (`HandKinematics::preshape`).
fn preshape_joints(hand: &HandModel, preshape: &str) -> Option<Vec<f64>> {
    let kin = graspdb_builder::hand::kinematics::HandKinematics::new(hand).ok()?;
    kin.preshape(preshape).ok()
}

/// The hand's superellipsoids posed by its forward kinematics (`HandKinematics::bodies`) at
/// `joints`, in the hand root frame. `None` (with a warning naming the hand) when the stored
/// hand model does not validate; the object and the contacts are still drawn.
fn hand_bodies(hand: &HandModel, joints: &[f64]) -> Option<Vec<HandBody>> {
    match graspdb_builder::hand::kinematics::HandKinematics::new(hand) {
        Ok(kin) => Some(
            kin.bodies(joints)
                .into_iter()
                .map(|b| HandBody {
                    pose: b.pose,
                    semi_axes: b.shape.semi_axes,
                    exponents: b.shape.exponents,
                })
                .collect(),
        ),
        Err(e) => {
            tracing::warn!("hand {:?} is not drawn: {e}", hand.name);
            None
        }
    }
}

/// A grasp's hand: from the body poses stored with it (object ← body, turned into hand
/// root ← body with the grasp pose), else from the forward kinematics of its joints.
fn grasp_bodies(
    hand: &HandModel,
    grasp: &Grasp,
    pose: &Isometry3<f64>,
) -> anyhow::Result<Option<Vec<HandBody>>> {
    if grasp.bodies.is_empty() {
        return Ok(hand_bodies(hand, &grasp.joints));
    }
    let root_from_object = pose.inverse();
    grasp
        .bodies
        .iter()
        .map(|b| {
            Ok(HandBody {
                pose: root_from_object * isometry(&b.pose)?,
                semi_axes: b.semi_axes,
                exponents: b.exponents,
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()
        .map(Some)
}

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub selection: Selection,
    /// Output scene: `.glb` (binary glTF: one node and one material per part) or `.ply`
    /// (one mesh, per-vertex colours).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let ext = args
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "glb" && ext != "ply" {
        bail!(
            "--out {}: the scene format comes from the extension, .glb or .ply",
            args.out.display()
        );
    }
    let selected = select(&args.selection)?;
    let scene = selected.combined_scene();
    match ext.as_str() {
        "glb" => glb::write_glb(&scene, &args.out)?,
        _ => ply::write_ply(&scene, &args.out)?,
    }
    let (v, t) = scene.counts();
    eprintln!(
        "wrote {}: {} parts ({} {} shown{}), {v} vertices, {t} triangles",
        args.out.display(),
        scene.parts.len(),
        selected.shown.len(),
        if selected.shown.is_empty() {
            "grasps or placements"
        } else if selected.shown.iter().any(|s| s.epsilon.is_none()) {
            "placements"
        } else {
            "grasps"
        },
        selected
            .hand
            .as_ref()
            .map(|h| format!(", hand {h}"))
            .unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}
