//! `graspdb export`: the object, the posed hand and the contacts of grasps or placements, as
//! a binary glTF or a coloured PLY scene. Also home of the selection options that `render`
//! shares ([`Selection`]) and of the scene assembly both commands use.

use anyhow::{anyhow, bail, Context};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::scene::{glb, palette, ply, ContactMarker, ContactStyle, HandBody, Scene};
use graspdb_schema::hand::HandModel;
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
    /// Hand name in the store (default: the first hand with grasps for the object).
    #[arg(long)]
    pub hand: Option<String>,
    /// Only grasps or placements of this preshape.
    #[arg(long)]
    pub preshape: Option<String>,
    /// Show the grasp of this rank (0 = best; stable first, then ε descending, then Ds
    /// ascending, the order of `graspdb query`). Default 0.
    #[arg(long, conflicts_with = "top")]
    pub rank: Option<usize>,
    /// Show the best N grasps (render: a grid of N tiles).
    #[arg(long)]
    pub top: Option<usize>,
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
}

impl Shown {
    /// Caption lines under a tile: rank and preshape, then Ds and ε.
    pub fn caption(&self) -> Vec<String> {
        let mut second = format!("Ds {:.4}", self.dissimilarity);
        if let Some(e) = self.epsilon {
            second.push_str(&format!("  ε {e:.4}"));
        }
        vec![format!("#{} {}", self.rank, self.preshape), second]
    }
}

/// The resolved selection: the object mesh and what to draw on it.
#[derive(Debug, Clone)]
pub struct Selected {
    pub object_name: String,
    pub object: SurfaceMesh,
    pub hand: Option<String>,
    pub shown: Vec<Shown>,
}

impl Selected {
    /// One scene holding the object and every shown grasp (parts named `rank_R/...` when
    /// more than one is shown).
    pub fn combined_scene(&self) -> Scene {
        let mut scene = self.object_scene();
        let style = self.style();
        let many = self.shown.len() > 1;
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
    match (&sel.store, &sel.object, &sel.mesh) {
        (Some(store), Some(object), None) => select_from_store(sel, store, object),
        (None, _, Some(mesh)) => select_from_mesh(sel, mesh),
        _ => bail!("give either --store DIR --object NAME, or --mesh FILE"),
    }
}

fn wanted(sel: &Selection) -> (usize, usize) {
    match (sel.rank, sel.top) {
        (_, Some(n)) => (0, n.max(1)),
        (Some(r), None) => (r, 1),
        (None, None) => (0, 1),
    }
}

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
    if sel.hand.is_some() || sel.rank.is_some() || sel.top.is_some() {
        // Unfinished: placements for a bare mesh need the descriptor stage and the per-object
        // pipeline on main; until then a mesh is shown alone.
        tracing::warn!(
            "--mesh shows the mesh alone for now: matching a hand against a bare mesh is not \
             wired yet (use --store/--object for grasps)"
        );
    }
    Ok(Selected {
        object_name: name,
        object: mesh,
        hand: None,
        shown: Vec::new(),
    })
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
    // The order of `graspdb query`: stable first, then ε descending, then Ds ascending.
    grasps.sort_by(|a, b| {
        b.stable
            .cmp(&a.stable)
            .then(b.epsilon.total_cmp(&a.epsilon))
            .then(a.dissimilarity.total_cmp(&b.dissimilarity))
    });
    let mut shown = Vec::new();
    if !grasps.is_empty() {
        if first >= grasps.len() {
            bail!(
                "--rank {first}: object {object:?} has only {} grasps for hand {:?}",
                grasps.len(),
                hand.name
            );
        }
        for (rank, g) in grasps.iter().enumerate().skip(first).take(count) {
            shown.push(Shown {
                rank,
                preshape: g.preshape.clone(),
                pose: isometry(&g.pose).with_context(|| format!("grasp of rank {rank}"))?,
                bodies: hand_bodies(&hand, &g.joints),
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
            });
        }
    } else {
        // No final grasps: show the matching placements (paper Fig. 6), by Ds.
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
        placements.sort_by(|a, b| a.1.dissimilarity.total_cmp(&b.1.dissimilarity));
        if first > 0 && first >= placements.len() {
            bail!(
                "--rank {first}: object {object:?} has only {} placements for hand {:?}",
                placements.len(),
                hand.name
            );
        }
        for (rank, (preshape, pl)) in placements.iter().enumerate().skip(first).take(count) {
            let joints = preshape_joints(&hand, preshape);
            shown.push(Shown {
                rank,
                preshape: preshape.clone(),
                pose: isometry(&pl.pose).with_context(|| format!("placement of rank {rank}"))?,
                bodies: joints.and_then(|j| hand_bodies(&hand, &j)),
                contacts: Vec::new(),
                dissimilarity: pl.dissimilarity,
                epsilon: None,
            });
        }
    }
    Ok(Selected {
        object_name: object.into(),
        object: mesh,
        hand: Some(hand.name),
        shown,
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

/// Joint values of a named preshape in `HandModel::joints` order (unlisted joints 0).
fn preshape_joints(hand: &HandModel, preshape: &str) -> Option<Vec<f64>> {
    let p = hand.preshapes.iter().find(|p| p.name == preshape)?;
    Some(
        hand.joints
            .iter()
            .map(|j| p.joints.get(&j.name).copied().unwrap_or(0.0))
            .collect(),
    )
}

/// The hand's superellipsoids posed by forward kinematics at `joints`, in the hand root
/// frame. Unfinished: the forward kinematics (`builder::hand::kinematics`) is not on main
/// yet, so for now the hand is left out of the scene (with a warning) and only the object
/// and the contacts are drawn.
fn hand_bodies(hand: &HandModel, _joints: &[f64]) -> Option<Vec<HandBody>> {
    tracing::warn!(
        "hand {:?} is not drawn: hand forward kinematics is not available in this build",
        hand.name
    );
    None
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
        "wrote {}: {} parts ({} grasps shown{}), {v} vertices, {t} triangles",
        args.out.display(),
        scene.parts.len(),
        selected.shown.len(),
        selected
            .hand
            .as_ref()
            .map(|h| format!(", hand {h}"))
            .unwrap_or_default()
    );
    Ok(ExitCode::SUCCESS)
}
