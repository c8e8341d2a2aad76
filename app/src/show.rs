//! What `export` and `render` show: an object (from a store, or a mesh file run through the
//! pipeline) and the grasps or placements to draw on it, in rank order (grasps: the query
//! index's order, [`crate::lookup`]; placements: Ds ascending), assembled into scenes.
//!
//! Nothing here prints: what the CLI should tell the user goes into [`Selected::notes`].

use crate::input::{self, LoadOptions, DEFAULT_HAND};
use crate::lookup::{self, Filter};
use crate::plan::{self, PlanFailure};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::{
    describe_hand_patch, describe_object, plan_placements, plan_with_descriptors, Described,
};
use graspdb_builder::scene::{palette, ContactMarker, ContactStyle, HandBody, Scene};
use graspdb_schema::hand::HandModel;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::pose::Pose;
use graspdb_schema::{Grasp, HandPlacement};
use nalgebra::{Isometry3, Point3, Vector3};
use std::path::{Path, PathBuf};

/// Where the object comes from.
#[derive(Debug, Clone)]
pub enum Source {
    /// A store object, its stored mesh and grasps.
    Store { dir: PathBuf, object: String },
    /// A mesh file, run through the pipeline here.
    Mesh { path: PathBuf, load: LoadOptions },
}

/// What to show (the flags of `export` and `render`, parsed).
#[derive(Debug, Clone)]
pub struct ShowRequest {
    pub source: Source,
    /// A `--hand` spec: with a store, a stored hand ([`lookup::stored_hand`]); with a mesh,
    /// any hand spec ([`input::load_hand`]; default the SAH).
    pub hand: Option<String>,
    pub preshape: Option<String>,
    /// Which of them, in rank order.
    pub pick: Pick,
    /// The matching placements instead of the final grasps.
    pub placements: bool,
    /// With a mesh: object samples (default the pipeline's m).
    pub samples: Option<u32>,
    /// With a mesh: the mesh alone.
    pub mesh_only: bool,
}

/// Which grasps (or placements) of the rank order to show: `--rank R` or `-k N`, never both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pick {
    /// The one of this rank (0 = best).
    Rank(usize),
    /// The N best (`-k N` / `--top N`). With a mesh and no preshape, every preshape of the
    /// hand is planned.
    Best(usize),
}

impl Default for Pick {
    /// The best one.
    fn default() -> Pick {
        Pick::Rank(0)
    }
}

impl Pick {
    /// The first rank shown and how many.
    fn range(self) -> (usize, usize) {
        match self {
            Pick::Rank(r) => (r, 1),
            Pick::Best(n) => (0, n.max(1)),
        }
    }
}

/// Why a selection failed; refusals list the valid names.
#[derive(Debug, thiserror::Error)]
pub enum ShowFailure {
    /// Loading the mesh, the hand or its preshape (as `plan` does).
    #[error(transparent)]
    Plan(#[from] PlanFailure),
    #[error(transparent)]
    Lookup(#[from] lookup::LookupFailure),
    #[error("{0}")]
    Other(String),
}

fn other(msg: impl Into<String>) -> ShowFailure {
    ShowFailure::Other(msg.into())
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
    /// What the user should be told (what was computed, what is shown instead of what).
    pub notes: Vec<String>,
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

    /// "grasps", "placements", or "grasps or placements" when nothing is shown.
    pub fn kind(&self) -> &'static str {
        if self.shown.is_empty() {
            "grasps or placements"
        } else if self.shown.iter().any(|s| s.epsilon.is_none()) {
            "placements"
        } else {
            "grasps"
        }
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

/// Resolves a request into an object mesh and the grasps to show.
pub fn select(req: &ShowRequest) -> Result<Selected, ShowFailure> {
    let mut selected = match &req.source {
        Source::Store { dir, object } => select_from_store(req, dir, object)?,
        Source::Mesh { path, load } => select_from_mesh(req, path, load)?,
    };
    selected.ranked = matches!(req.pick, Pick::Best(_));
    Ok(selected)
}

/// The preshape a mesh is planned with when neither a preshape nor `--top` is given.
pub const DEFAULT_PRESHAPE: &str = "paper_closed";

/// Runs the pipeline on a mesh file (`pipeline::plan_with_descriptors` per preshape, the
/// object descriptors computed once) and shows its grasps, or with `placements` only the
/// placements `plan` would finish (`pipeline::plan_placements`), no final configuration.
fn select_from_mesh(
    req: &ShowRequest,
    path: &Path,
    load: &LoadOptions,
) -> Result<Selected, ShowFailure> {
    if req.mesh_only {
        let object = input::load_object(path, load).map_err(PlanFailure::from)?;
        return Ok(Selected {
            object_name: object.name,
            object: object.prepared.mesh,
            hand: None,
            shown: Vec::new(),
            ranked: false,
            notes: Vec::new(),
        });
    }
    // The object, the hand, its kinematics and a given preshape, as `plan` loads them.
    let hand_spec = req.hand.as_deref().unwrap_or(DEFAULT_HAND);
    let plan::Inputs {
        object,
        hand,
        kinematics: kin,
    } = plan::inputs(path, load, hand_spec, req.preshape.as_deref())?;
    let (name, mesh) = (object.name, object.prepared.mesh);
    let (model, origin) = (hand.model, hand.origin);
    let mut notes = Vec::new();
    let preshapes: Vec<String> = match (&req.preshape, req.pick) {
        (Some(p), _) => vec![p.clone()],
        (None, Pick::Best(_)) => model.preshapes.iter().map(|p| p.name.clone()).collect(),
        (None, Pick::Rank(_)) => {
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
        return Err(other(format!(
            "hand {:?} ({origin}) has no preshapes",
            model.name
        )));
    }
    let mut params = BuildParameters::default();
    if let Some(n) = req.samples {
        if n == 0 {
            return Err(other("--samples 0: at least one object sample is needed"));
        }
        params.sampling.samples = n;
    }
    let descriptors = describe_object(&mesh, &params, &load.budget)
        .map_err(|e| other(format!("{}: {e}", path.display())))?;
    notes.push(format!(
        "{name}: hand {} ({origin}), {} of {} sampled patches described",
        model.name,
        descriptors.len(),
        params.sampling.samples
    ));
    let mut placements: Vec<(String, HandPlacement)> = Vec::new();
    let mut grasps: Vec<Grasp> = Vec::new();
    let file = path.display();
    for p in &preshapes {
        let (hand_patch, _) = describe_hand_patch(&kin, p, &params, &load.budget)
            .map_err(|e| other(e.to_string()))?;
        let input = Described {
            mesh: &mesh,
            descriptors: &descriptors,
            hand_patch: &hand_patch,
            kin: &kin,
            preshape: p,
        };
        if req.placements {
            let matched = plan_placements(&input, &params, &load.budget)
                .map_err(|e| other(format!("{file}: placing preshape {p:?}: {e}")))?;
            notes.push(format!("  {p}: {} placements", matched.len()));
            placements.extend(matched.into_iter().map(|m| (p.clone(), m)));
        } else {
            let plan = plan_with_descriptors(&input, &params, &load.budget)
                .map_err(|e| other(format!("{file}: preshape {p:?}: {e}")))?;
            let stable = plan.grasps.iter().filter(|g| g.is_stable()).count();
            notes.push(format!(
                "  {p}: {} placements, {} finished ({} penetration-free grasps, {stable} stable)",
                plan.placements.len(),
                (params.matching.top_candidates as usize).min(plan.placements.len()),
                plan.grasps.len()
            ));
            if stable == 0 {
                if let Some(r) = plan.reasons.first() {
                    notes.push(format!("    {r}"));
                }
            }
            placements.extend(plan.placements.into_iter().map(|m| (p.clone(), m)));
            grasps.extend(plan.grasps);
        }
    }
    let (first, count) = req.pick.range();
    let shown = if !req.placements && !grasps.is_empty() {
        lookup::rank_grasps(&mut grasps);
        let stable = grasps.iter().filter(|g| g.is_stable()).count();
        notes.push(format!(
            "{name}: {} placements, {} grasps ({stable} stable) over {} preshape(s); showing \
             grasps by stability, ε, Ds",
            placements.len(),
            grasps.len(),
            preshapes.len()
        ));
        shown_grasps(&model, grasps.iter(), first, count, &name)?
    } else {
        notes.push(if placements.is_empty() {
            format!("{name}: no placement matched; showing the mesh alone")
        } else if !req.placements {
            format!(
                "{name}: no penetration-free grasp; showing the matching placements by Ds instead"
            )
        } else {
            format!(
                "{name}: {} placements over {} preshape(s); showing them by Ds",
                placements.len(),
                preshapes.len()
            )
        });
        shown_placements(&model, placements, first, count, &name)?
    };
    Ok(Selected {
        object_name: name,
        object: mesh,
        hand: Some(model.name),
        shown,
        ranked: false,
        notes,
    })
}

/// Grasps already in rank order → what to draw, ranks `first..first + count`.
fn shown_grasps<'g>(
    hand: &HandModel,
    grasps: impl ExactSizeIterator<Item = &'g Grasp>,
    first: usize,
    count: usize,
    object: &str,
) -> Result<Vec<Shown>, ShowFailure> {
    let total = grasps.len();
    if first >= total {
        return Err(other(format!(
            "--rank {first}: object {object:?} has only {total} grasps for hand {:?}",
            hand.name
        )));
    }
    let mut shown = Vec::new();
    for (rank, g) in grasps.enumerate().skip(first).take(count) {
        let pose = isometry(&g.pose).map_err(|e| other(format!("grasp of rank {rank}: {e}")))?;
        shown.push(Shown {
            rank,
            preshape: g.preshape.clone(),
            pose,
            bodies: grasp_bodies(hand, g, &pose)
                .map_err(|e| other(format!("hand bodies of the grasp of rank {rank}: {e}")))?,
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
            stable: Some(g.is_stable()),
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
) -> Result<Vec<Shown>, ShowFailure> {
    placements.sort_by(|a, b| a.1.dissimilarity.total_cmp(&b.1.dissimilarity));
    if first > 0 && first >= placements.len() {
        return Err(other(format!(
            "--rank {first}: object {object:?} has only {} placements for hand {:?}",
            placements.len(),
            hand.name
        )));
    }
    // Drawn as stored, without the preshape self-penetration check (an older store's hand).
    let kin = HandKinematics::resolve(hand);
    let mut shown = Vec::new();
    for (rank, (preshape, pl)) in placements.iter().enumerate().skip(first).take(count) {
        let joints = kin.as_ref().ok().and_then(|k| k.preshape(preshape).ok());
        shown.push(Shown {
            rank,
            preshape: preshape.clone(),
            pose: isometry(&pl.pose)
                .map_err(|e| other(format!("placement of rank {rank}: {e}")))?,
            bodies: joints.and_then(|j| hand_bodies(hand, &j)),
            contacts: Vec::new(),
            dissimilarity: pl.dissimilarity,
            epsilon: None,
            stable: None,
        });
    }
    Ok(shown)
}

fn select_from_store(req: &ShowRequest, dir: &Path, object: &str) -> Result<Selected, ShowFailure> {
    let store = lookup::open_store(dir)?;
    lookup::object(&store, object)?;
    let stored = store
        .object_mesh(object)
        .map_err(lookup::LookupFailure::from)?
        .ok_or_else(|| {
            other(format!(
                "object {object:?} has no stored mesh in {}",
                dir.display()
            ))
        })?;
    let mesh = SurfaceMesh {
        positions: stored.positions.iter().map(|p| Point3::from(*p)).collect(),
        triangles: stored.triangles,
        normals: stored.normals.iter().map(|n| Vector3::from(*n)).collect(),
    };
    let og = match lookup::object_grasps(&store, object, req.hand.as_deref()) {
        Ok(og) => og,
        Err(lookup::LookupFailure::NoHand) => {
            return Ok(Selected {
                object_name: object.into(),
                object: mesh,
                hand: None,
                shown: Vec::new(),
                ranked: false,
                notes: vec![format!("{object}: the store holds no hand")],
            })
        }
        Err(e) => return Err(e.into()),
    };
    let mut notes: Vec<String> = og
        .damaged_elsewhere
        .iter()
        .map(|d| {
            format!(
                "warning: grasps of ({}, {}) are damaged: {}",
                d.object, d.hand, d.reason
            )
        })
        .chain(
            og.damaged_objects
                .iter()
                .map(|d| format!("warning: object {:?} is damaged: {}", d.name, d.reason)),
        )
        .collect();
    let hand = &og.hand;
    let ranked = lookup::rank(
        &og,
        &Filter {
            preshape: req.preshape.clone(),
            ..Filter::default()
        },
    )?;
    let (first, count) = req.pick.range();
    let shown = if !req.placements && !ranked.is_empty() {
        shown_grasps(
            hand,
            ranked.iter().map(|r| &og.grasps[r.source]),
            first,
            count,
            object,
        )?
    } else {
        if !req.placements {
            notes.push(format!(
                "{object}: no grasps for hand {}; showing the matching placements by Ds",
                hand.name
            ));
            notes.extend(og.reasons.iter().map(|r| format!("  {r}")));
        }
        // The matching placements (paper Fig. 6), by Ds.
        let preshapes: Vec<String> = match &req.preshape {
            Some(p) => vec![p.clone()],
            None => hand.preshapes.iter().map(|p| p.name.clone()).collect(),
        };
        let mut placements: Vec<(String, HandPlacement)> = Vec::new();
        for p in &preshapes {
            for pl in store
                .placements(object, &hand.name, p)
                .map_err(lookup::LookupFailure::from)?
            {
                placements.push((p.clone(), pl));
            }
        }
        shown_placements(hand, placements, first, count, object)?
    };
    Ok(Selected {
        object_name: object.into(),
        object: mesh,
        hand: Some(hand.name.clone()),
        shown,
        ranked: false,
        notes,
    })
}

/// Object ← hand root from a stored pose; an invalid pose is an error, never a panic.
pub fn isometry(pose: &Pose) -> Result<Isometry3<f64>, String> {
    pose.to_isometry()
        .ok_or_else(|| format!("invalid pose {pose:?} (non-finite or non-unit quaternion)"))
}

/// The hand's superellipsoids posed by its forward kinematics (`HandKinematics::bodies`) at
/// `joints`, in the hand root frame. `None` (with a warning naming the hand) when the stored
/// hand model does not validate; the object and the contacts are still drawn.
fn hand_bodies(hand: &HandModel, joints: &[f64]) -> Option<Vec<HandBody>> {
    match HandKinematics::resolve(hand) {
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
) -> Result<Option<Vec<HandBody>>, String> {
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
        .collect::<Result<Vec<_>, String>>()
        .map(Some)
}
