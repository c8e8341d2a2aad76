//! The batch build driver: objects × hands × preshapes into a new store generation.
//!
//! [`run_build`] collects the inputs ([`inputs`]), keeps this shard's objects ([`shard`]),
//! opens a new generation with [`graspdb_store::StoreWriter`] (seeded with the previous
//! generation's records), computes what changed and commits. The geometry comes through the
//! [`stages::Stages`] trait ([`geometry::GeometryStages`] is `graspdb-builder`'s pipeline), so
//! this module is about scheduling and bookkeeping only; it talks to the store directly (the
//! builder knows nothing of the store, the store nothing of the builder). Progress goes to a
//! [`progress::Progress`]; the driver prints nothing.
//!
//! Incremental rules (all hashes FNV-1a 64, [`graspdb_store::hash`]):
//! * object: `H(mesh file bytes, scale spec, sampling + geodesic parameters)`; an object whose
//!   stored record has that hash keeps its stored mesh and descriptors (a new preshape or hand
//!   reuses them);
//! * hand patch: `H(hand model, preshape, hand-mesh + geodesic parameters)`; a new object
//!   reuses the stored hand patches;
//! * unit (object, hand, preshape): `H(object hash, hand patch hash, friction, all
//!   parameters)`; a unit whose stored placements and grasps carry it is skipped.
//!
//! An object that fails (unreadable, broken mesh, a stage error) is recorded with its file and
//! reason in the build metadata, its stale records are removed, and the batch goes on. Work is
//! parallel over objects with rayon; within an object the units run in order.
//!
//! Crash safety comes from the store: nothing is visible until [`StoreWriter::commit`] switches
//! `CURRENT`, so a build killed at any moment leaves the previous complete generation current
//! and the next build redoes only what that generation lacks. With
//! [`BuildOptions::checkpoint_every`] = K, every K objects (in input order) that changed
//! something are committed as a generation of their own, so a killed build loses at most the
//! chunk it was in; each checkpoint is a complete, consistent store (per object, either the
//! old or the new records), with the failures and timings so far in its metadata.

pub mod geometry;
pub mod inputs;
pub mod progress;
pub mod shard;
pub mod stages;

use crate::input;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::store_records::{GraspSet, StageTiming};
use graspdb_schema::{
    BuildMetadata, BuildParameters, FailedInput, HandModel, ObjectRecord, PatchDescriptor,
    StoredMesh, SCHEMA_VERSION,
};
use graspdb_store::hash::{hash_value, Fnv64};
use graspdb_store::{generation, StoreError, StoreWriter};
use nalgebra::Point3;
use progress::{NoProgress, Progress};
use rayon::prelude::*;
use shard::Shard;
use stages::{ObjectFile, PlanUnit, PreparedObject, ScaleSpec, Stages};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What to build.
#[derive(Debug, Clone)]
pub struct BuildOptions {
    pub store: PathBuf,
    /// Mesh files, folders and manifests.
    pub objects: Vec<PathBuf>,
    /// Hands: files, or names of hands already in the store, built-in hands or
    /// `data/hands/NAME.toml` ([`crate::input::hand_text`]).
    pub hands: Vec<String>,
    /// A hand given as text, `(origin for messages, TOML)`, used only when `hands` is empty
    /// and the store holds no hands yet (the CLI passes the SAH hand embedded in the binary).
    pub default_hand: Option<(String, String)>,
    /// Preshapes to build; empty = every preshape of every hand.
    pub preshapes: Vec<String>,
    pub params: BuildParameters,
    /// Default scaling when the manifest gives none: `Some(m)` = longest side m, `None` = as
    /// given.
    pub longest_side: Option<f64>,
    pub shard: Option<Shard>,
    /// Generations kept after commit.
    pub keep: usize,
    /// Commit a generation after every this many objects (in input order), so that a build
    /// killed late resumes from the last checkpoint; `None` or 0: commit only at the end.
    pub checkpoint_every: Option<usize>,
    /// Metres per unit of the mesh files' coordinates (`--unit`: mm = 0.001, cm = 0.01, m = 1,
    /// in = 0.0254), applied before a manifest `scale`; ignored with a longest side.
    pub unit: f64,
    /// Input files larger than this are refused (bytes).
    pub max_input_bytes: u64,
}

/// The default [`BuildOptions::max_input_bytes`]: 512 MiB.
pub const DEFAULT_MAX_INPUT_BYTES: u64 = 512 * 1024 * 1024;

/// What a build did (`build --json` prints it).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BuildSummary {
    pub generation: u64,
    /// The store's identity (hyphenated UUID), made when the store was created.
    pub store_id: String,
    pub objects: usize,
    pub objects_skipped: usize,
    pub units_built: u64,
    pub units_skipped: u64,
    pub grasps: u64,
    pub stable: u64,
    pub failed: Vec<FailedInput>,
    pub wall_seconds: f64,
}

/// Errors that stop a whole build (per-object problems never do).
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A hand that cannot be used: a `--hand` that names nothing or cannot be read, a hand
    /// file that does not parse or validate, or a hand over the memory budget or none of whose
    /// preshapes can be meshed. The message starts with the hand as it was found (the spec,
    /// its file, the built-in or the stored hand), once, and says why.
    #[error("{0}")]
    Hand(String),
    #[error("no hand given and none stored")]
    NoHand,
    #[error("preshape {preshape:?} is in none of the hands (they have: {known})")]
    UnknownPreshape { preshape: String, known: String },
}

#[derive(Default)]
struct Timings(Mutex<BTreeMap<&'static str, (f64, u64)>>);

impl Timings {
    fn add(&self, stage: &'static str, since: Instant) {
        if let Ok(mut m) = self.0.lock() {
            let e = m.entry(stage).or_insert((0.0, 0));
            e.0 += since.elapsed().as_secs_f64();
            e.1 += 1;
        }
    }
    fn snapshot(&self) -> Vec<StageTiming> {
        self.0
            .lock()
            .map(|m| m.clone())
            .unwrap_or_default()
            .into_iter()
            .map(|(stage, (seconds, items))| StageTiming {
                stage: stage.to_string(),
                seconds,
                items,
            })
            .collect()
    }
    fn into_vec(self) -> Vec<StageTiming> {
        self.snapshot()
    }
}

/// A hand and the preshapes to build for it, with their hand patches' hashes.
struct HandJob {
    model: HandModel,
    /// Where the hand came from, for messages: its file, built-in origin or "stored hand NAME".
    origin: String,
    preshapes: Vec<String>,
}

fn object_hash(bytes: &[u8], scale: ScaleSpec, params: &BuildParameters) -> u64 {
    Fnv64::new()
        .write_field(bytes)
        .write_u64(hash_value(&scale))
        .write_u64(hash_value(&params.sampling))
        .write_u64(hash_value(&params.geodesic))
        .finish()
}

fn hand_patch_hash(hand: &HandModel, preshape: &str, params: &BuildParameters) -> u64 {
    Fnv64::new()
        .write_u64(hash_value(hand))
        .write_field(preshape.as_bytes())
        .write_u64(hash_value(&params.hand_mesh))
        .write_u64(hash_value(&params.geodesic))
        .finish()
}

fn unit_hash(object: u64, hand_patch: u64, params: &BuildParameters) -> u64 {
    Fnv64::new()
        .write_u64(object)
        .write_u64(hand_patch)
        .write_u64(hash_value(params))
        .finish()
}

fn stored_mesh(mesh: &SurfaceMesh) -> StoredMesh {
    StoredMesh {
        positions: mesh.positions.iter().map(|p| [p.x, p.y, p.z]).collect(),
        triangles: mesh.triangles.clone(),
        normals: mesh.normals.iter().map(|n| [n.x, n.y, n.z]).collect(),
    }
}

/// Rebuilds a [`SurfaceMesh`] from a stored one (indices were valid when stored; a damaged
/// record fails its checksum before it gets here, but check anyway).
fn surface_mesh(m: &StoredMesh) -> Result<SurfaceMesh, String> {
    let n = m.positions.len();
    if m.triangles.iter().flatten().any(|&i| i as usize >= n) {
        return Err("stored mesh has an index out of range".to_string());
    }
    Ok(SurfaceMesh::new(
        m.positions
            .iter()
            .map(|p| Point3::new(p[0], p[1], p[2]))
            .collect(),
        m.triangles.clone(),
    ))
}

fn now_unix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Outcome of one object.
enum ObjectOutcome {
    /// Nothing to do; `units` is how many (hand, preshape) units were current.
    Skipped {
        units: u64,
    },
    Built {
        units_built: u64,
        units_skipped: u64,
    },
    Failed(FailedInput),
}

struct Ctx<'a> {
    stages: &'a dyn Stages,
    writer: &'a StoreWriter,
    hands: &'a [HandJob],
    /// (hand, preshape) → (hand patch hash, record).
    patches: &'a BTreeMap<(String, String), graspdb_schema::store_records::HandPatchRecord>,
    params: &'a BuildParameters,
    timings: &'a Timings,
    grasps: &'a AtomicU64,
    stable: &'a AtomicU64,
    max_input_bytes: u64,
}

/// `reason` without a leading `FILE: ` (the loader's messages start with the file), because a
/// failure record names its file beside its reason: `failed: FILE: REASON`, not the file twice.
fn without_file(reason: &str, file: &str) -> String {
    reason
        .strip_prefix(file)
        .and_then(|r| r.strip_prefix(": "))
        .unwrap_or(reason)
        .to_string()
}

fn build_object(
    ctx: &Ctx<'_>,
    file: &Path,
    name: &str,
    scale: ScaleSpec,
    friction: f64,
) -> Result<ObjectOutcome, StoreError> {
    let fail = |reason: String| {
        let file = file.display().to_string();
        Ok(ObjectOutcome::Failed(FailedInput {
            reason: without_file(&reason, &file),
            file,
        }))
    };
    let t = Instant::now();
    // A FIFO or device named `*.obj` would block the read forever (holding the writer lock),
    // and a huge file would be read whole: both are refused before opening.
    match std::fs::metadata(file) {
        Ok(m) if !m.is_file() => {
            return fail("not a regular file (a FIFO, device or socket): refused".to_string())
        }
        Ok(m) if m.len() > ctx.max_input_bytes => {
            return fail(format!(
                "{} bytes, over the input size limit of {} bytes",
                m.len(),
                ctx.max_input_bytes
            ))
        }
        Ok(_) => {}
        Err(e) => return fail(format!("cannot read: {e}")),
    }
    let bytes = match std::fs::read(file) {
        Ok(b) => b,
        Err(e) => return fail(format!("cannot read: {e}")),
    };
    let ohash = object_hash(&bytes, scale, ctx.params);
    let mut params = ctx.params.clone();
    params.stability.friction = friction;
    // Which units are out of date?
    let mut todo = Vec::new();
    let mut skipped = 0u64;
    for hj in ctx.hands {
        for p in &hj.preshapes {
            let Some(patch) = ctx.patches.get(&(hj.model.name.clone(), p.clone())) else {
                continue;
            };
            let uhash = unit_hash(ohash, patch.input_hash, &params);
            if ctx.writer.results_hash(name, &hj.model.name, p)? == Some(uhash) {
                skipped += 1;
            } else {
                todo.push((hj, p.as_str(), patch, uhash));
            }
        }
    }
    let stored = ctx.writer.object(name)?;
    let object_current = stored.as_ref().is_some_and(|o| o.input_hash == ohash);
    if todo.is_empty() && object_current {
        ctx.timings.add("hash", t);
        return Ok(ObjectOutcome::Skipped { units: skipped });
    }
    // Descriptors: reuse when the object is unchanged, else load and describe.
    let reused = if object_current {
        match (
            ctx.writer.object_mesh(name)?,
            ctx.writer.object_patches(name)?,
        ) {
            (Some(m), Some(d)) => surface_mesh(&m).ok().map(|mesh| {
                let rec = stored.clone();
                (mesh, d, rec)
            }),
            _ => None,
        }
    } else {
        None
    };
    ctx.timings.add("hash", t);
    let (prepared, descriptors) = match reused {
        Some((mesh, d, Some(rec))) => (
            PreparedObject {
                mesh,
                object_scale: rec.object_scale,
                closed: rec.closed,
                warnings: rec.warnings,
            },
            d,
        ),
        _ => {
            let mut object_timings = graspdb_schema::StageTimings::default();
            let t = Instant::now();
            let object_file = ObjectFile {
                path: file,
                bytes: &bytes,
                scale,
            };
            let prepared = match ctx.stages.load_object(&object_file) {
                Ok(p) => p,
                Err(reason) => return fail(reason),
            };
            object_timings.load = t.elapsed().as_secs_f64();
            ctx.timings.add("load", t);
            let t = Instant::now();
            let descriptors: Vec<PatchDescriptor> =
                match ctx.stages.describe_object(&prepared, ctx.params) {
                    Ok(d) => d,
                    Err(reason) => return fail(format!("descriptors: {reason}")),
                };
            object_timings.descriptors = t.elapsed().as_secs_f64();
            ctx.timings.add("descriptors", t);
            let t = Instant::now();
            let record = ObjectRecord {
                name: name.to_string(),
                file: file.display().to_string(),
                mesh_hash: graspdb_store::hash::hash_bytes(&bytes),
                object_scale: prepared.object_scale,
                friction,
                vertex_count: prepared.mesh.positions.len() as u32,
                face_count: prepared.mesh.triangles.len() as u32,
                area: prepared.mesh.area(),
                volume: prepared.mesh.signed_volume(),
                closed: prepared.closed,
                descriptors: descriptors.len() as u32,
                warnings: prepared.warnings.clone(),
                input_hash: ohash,
                timings: object_timings,
            };
            if !object_current {
                // Units of other hands/preshapes computed from the old mesh are stale now.
                ctx.writer.remove_object(name)?;
            }
            ctx.writer
                .put_object(&record, &stored_mesh(&prepared.mesh), &descriptors)?;
            ctx.timings.add("write", t);
            if !object_current {
                // Everything must be redone against the new descriptors.
                todo.clear();
                skipped = 0;
                for hj in ctx.hands {
                    for p in &hj.preshapes {
                        if let Some(patch) = ctx.patches.get(&(hj.model.name.clone(), p.clone())) {
                            todo.push((
                                hj,
                                p.as_str(),
                                patch,
                                unit_hash(ohash, patch.input_hash, &params),
                            ));
                        }
                    }
                }
            }
            (prepared, descriptors)
        }
    };
    let mut built = 0;
    for (hj, preshape, patch, uhash) in todo {
        let t = Instant::now();
        let unit = PlanUnit {
            object: &prepared,
            descriptors: &descriptors,
            hand: &hj.model,
            hand_patch: patch,
            params: &params,
        };
        let out = match ctx.stages.plan(&unit) {
            Ok(o) => o,
            Err(reason) => {
                ctx.writer.remove_object(name)?;
                return fail(format!("{}/{preshape}: {reason}", hj.model.name));
            }
        };
        ctx.timings.add("plan", t);
        let t = Instant::now();
        ctx.grasps
            .fetch_add(out.grasps.len() as u64, Ordering::Relaxed);
        ctx.stable.fetch_add(
            out.grasps.iter().filter(|g| g.is_stable()).count() as u64,
            Ordering::Relaxed,
        );
        let set = GraspSet {
            object: name.to_string(),
            hand: hj.model.name.clone(),
            preshape: preshape.to_string(),
            grasps: out.grasps,
            reasons: out.reasons,
            input_hash: uhash,
            timings: out.timings,
        };
        ctx.writer.put_results(&set, &out.placements)?;
        ctx.timings.add("write", t);
        built += 1;
    }
    Ok(ObjectOutcome::Built {
        units_built: built,
        units_skipped: skipped,
    })
}

/// Loads the hands: the given specs (a file, a hand already in the store, a built-in hand or
/// `data/hands/NAME.toml`; see [`crate::input`]), else the hands already in the store, else
/// the default hand.
fn load_hands(
    opts: &BuildOptions,
    stages: &dyn Stages,
    writer: &StoreWriter,
) -> Result<Vec<HandJob>, BuildError> {
    let mut models = Vec::new();
    let stored: Vec<&str> = writer
        .previous_metadata()
        .map(|m| m.hands.iter().map(|(h, _)| h.as_str()).collect())
        .unwrap_or_default();
    for spec in &opts.hands {
        if !Path::new(spec).is_file() && stored.contains(&spec.as_str()) {
            if let Some(m) = writer.hand(spec)? {
                models.push((m, format!("stored hand {spec}")));
                continue;
            }
        }
        let (origin, text) =
            input::hand_text(spec, &stored).map_err(|e| BuildError::Hand(e.to_string()))?;
        let model = stages
            .load_hand(Path::new(&origin), &text)
            .map_err(BuildError::Hand)?;
        models.push((model, origin));
    }
    if models.is_empty() {
        if let Some(meta) = writer.previous_metadata() {
            for (h, _) in &meta.hands {
                if let Some(m) = writer.hand(h)? {
                    models.push((m, format!("stored hand {h}")));
                }
            }
        }
    }
    if models.is_empty() {
        if let Some((origin, text)) = &opts.default_hand {
            let model = stages
                .load_hand(Path::new(origin), text)
                .map_err(BuildError::Hand)?;
            models.push((model, origin.clone()));
        }
    }
    if models.is_empty() {
        return Err(BuildError::NoHand);
    }
    let mut jobs = Vec::new();
    for (model, origin) in models {
        let preshapes: Vec<String> = model
            .preshapes
            .iter()
            .map(|p| p.name.clone())
            .filter(|p| opts.preshapes.is_empty() || opts.preshapes.contains(p))
            .collect();
        jobs.push(HandJob {
            model,
            origin,
            preshapes,
        });
    }
    for want in &opts.preshapes {
        if !jobs.iter().any(|j| j.preshapes.contains(want)) {
            let known: Vec<String> = jobs
                .iter()
                .flat_map(|j| j.model.preshapes.iter().map(|p| p.name.clone()))
                .collect();
            return Err(BuildError::UnknownPreshape {
                preshape: want.clone(),
                known: known.join(", "),
            });
        }
    }
    Ok(jobs)
}

/// Runs one build (see the module docs) without reporting progress. Per-object failures are
/// in the summary's `failed`; the `Err` cases stop the whole build before anything is
/// published.
pub fn run_build(opts: &BuildOptions, stages: &dyn Stages) -> Result<BuildSummary, BuildError> {
    run_build_reporting(opts, stages, &NoProgress)
}

/// [`run_build`], reporting each finished object and checkpoint to `progress`. A build that
/// created its store directory and fails before it published anything (no generation file, no
/// `CURRENT`) removes the directory again, so a mistyped `--hand` leaves no empty store behind.
pub fn run_build_reporting(
    opts: &BuildOptions,
    stages: &dyn Stages,
    progress: &dyn Progress,
) -> Result<BuildSummary, BuildError> {
    let existed = opts.store.exists();
    let r = build_reporting(opts, stages, progress);
    // Whatever the error: only what published nothing is removed (unreadable counts as
    // published).
    let published = || {
        opts.store.join(generation::CURRENT).exists()
            || generation::list_generations(&opts.store).map_or(true, |g| !g.is_empty())
    };
    if r.is_err() && !existed && opts.store.is_dir() && !published() {
        if let Err(e) = std::fs::remove_dir_all(&opts.store) {
            tracing::warn!("could not remove {}: {e}", opts.store.display());
        }
    }
    r
}

fn build_reporting(
    opts: &BuildOptions,
    stages: &dyn Stages,
    progress: &dyn Progress,
) -> Result<BuildSummary, BuildError> {
    let wall = Instant::now();
    let started_unix = now_unix();
    let timings = Timings::default();
    let mut writer = StoreWriter::begin(&opts.store)?;
    writer.set_keep(opts.keep);
    let hands = load_hands(opts, stages, &writer)?;
    // Hands over the memory budget fail the build here, before any hand patch is computed
    // and before anything is committed.
    for hj in &hands {
        for p in &hj.preshapes {
            stages
                .check_hand(&hj.model, p, &opts.params)
                .map_err(|reason| {
                    BuildError::Hand(format!(
                        "{}: preshape {p}: {reason}; nothing was published",
                        hj.origin
                    ))
                })?;
        }
    }

    // Hand patches, in parallel, reused when their hash is unchanged.
    let mut failed: Vec<FailedInput> = Vec::new();
    let patch_jobs: Vec<(&HandJob, &String)> = hands
        .iter()
        .flat_map(|h| h.preshapes.iter().map(move |p| (h, p)))
        .collect();
    let results: Vec<Result<Option<_>, StoreError>> = patch_jobs
        .par_iter()
        .map(|(hj, p)| {
            let t = Instant::now();
            let hash = hand_patch_hash(&hj.model, p, &opts.params);
            if let Some(rec) = writer.hand_patch(&hj.model.name, p)? {
                if rec.input_hash == hash {
                    return Ok(Some(Ok(rec)));
                }
            }
            let r = stages
                .hand_patch(&hj.model, p, &opts.params)
                .map(|mut rec| {
                    rec.input_hash = hash;
                    rec
                });
            timings.add("hand_patch", t);
            if let Ok(rec) = &r {
                writer.put_hand_patch(rec)?;
            }
            Ok(Some(
                r.map_err(|e| (hj.model.name.clone(), (*p).clone(), e)),
            ))
        })
        .collect();
    let mut patches = BTreeMap::new();
    for r in results {
        match r? {
            Some(Ok(rec)) => {
                patches.insert((rec.hand.clone(), rec.preshape.clone()), rec);
            }
            Some(Err((hand, p, reason))) => failed.push(FailedInput {
                file: format!("hand {hand}, preshape {p}"),
                reason,
            }),
            None => {}
        }
    }
    // A hand none of whose preshapes can be meshed fails the build before anything is
    // committed (it used to be stored, replacing the good hand, and poison later builds).
    for hj in &hands {
        if !hj.preshapes.is_empty()
            && !hj
                .preshapes
                .iter()
                .any(|p| patches.contains_key(&(hj.model.name.clone(), p.clone())))
        {
            let why = failed
                .iter()
                .find(|f| f.file.starts_with(&format!("hand {}, ", hj.model.name)))
                .map_or(String::new(), |f| f.reason.clone());
            return Err(BuildError::Hand(format!(
                "{}: no preshape of this hand can be meshed ({why}); nothing was published",
                hj.origin
            )));
        }
    }
    for hj in &hands {
        writer.put_hand(&hj.model)?;
    }

    // Objects of this shard.
    let found = inputs::collect(&opts.objects);
    for (path, reason) in &found.errors {
        failed.push(FailedInput {
            file: path.display().to_string(),
            reason: reason.clone(),
        });
    }
    // Shards balanced by cost (vertices × preshapes), the same assignment in every shard.
    let assignment = match opts.shard {
        Some(s) => {
            let preshapes: usize = hands.iter().map(|h| h.preshapes.len()).sum();
            let mut first = BTreeMap::new();
            for file in &found.files {
                first
                    .entry(inputs::object_name(file))
                    .or_insert_with(|| file.clone());
            }
            let costs: Vec<(String, u64)> = first
                .into_par_iter()
                .map(|(name, file)| {
                    let cost = shard::object_cost(shard::vertex_count(&file), preshapes);
                    (name, cost)
                })
                .collect();
            shard::assign(&costs, s.count)
        }
        None => BTreeMap::new(),
    };
    if let Some(s) = opts.shard {
        // An object the assignment now gives another shard (the batch changed) leaves this
        // shard's store, so that the merge sees each object once.
        for name in writer.object_names()? {
            if assignment.get(&name).is_some_and(|&i| i != s.index) {
                writer.remove_object(&name)?;
            }
        }
    }
    let mut seen = BTreeMap::new();
    let mut work = Vec::new();
    for file in &found.files {
        let name = inputs::object_name(file);
        if let Some(s) = opts.shard {
            if !s.owns_in(&assignment, &name) {
                continue;
            }
        }
        if name.len() >= graspdb_schema::ipc::NAME_LEN {
            failed.push(FailedInput {
                file: file.display().to_string(),
                reason: format!(
                    "object name {name:?} is {} bytes, longer than the {} a query request can carry: rename the file",
                    name.len(),
                    graspdb_schema::ipc::NAME_LEN - 1
                ),
            });
            continue;
        }
        if found.held(file, &name) {
            // Its bad manifest is in `failed` already; built with the defaults it would be
            // wrong (a mm mesh as metres), so it stays as stored.
            continue;
        }
        if let Some(first) = seen.insert(name.clone(), file.clone()) {
            failed.push(FailedInput {
                file: file.display().to_string(),
                reason: format!(
                    "object name {name:?} is already taken by {} (names are file stems)",
                    first.display()
                ),
            });
            continue;
        }
        let o = found.options.get(&name).cloned().unwrap_or_default();
        let scale = match (o.scale, o.longest_side, opts.longest_side) {
            (Some(f), _, _) => ScaleSpec::Factor(f * opts.unit),
            (None, Some(l), _) | (None, None, Some(l)) => ScaleSpec::LongestSide(l),
            (None, None, None) => ScaleSpec::Factor(opts.unit),
        };
        let friction = o.friction.unwrap_or(opts.params.stability.friction);
        work.push((file.clone(), name, scale, friction));
    }

    progress.start(work.len() as u64);
    let done = AtomicU64::new(0);
    let (grasps, stable) = (AtomicU64::new(0), AtomicU64::new(0));
    // Objects are built in chunks of `checkpoint_every` (in input order, each chunk in
    // parallel); every chunk but the last is committed as a generation of its own, so a build
    // killed later resumes from there.
    let chunk = match opts.checkpoint_every {
        Some(k) if k > 0 => k,
        _ => work.len().max(1),
    };
    let chunks: Vec<_> = work.chunks(chunk).collect();
    let (mut units_built, mut units_skipped, mut skipped_objects) = (0, 0, 0);
    let hands_built: Vec<(String, Vec<String>)> = hands
        .iter()
        .map(|h| (h.model.name.clone(), h.preshapes.clone()))
        .collect();
    let metadata = |failed: &[FailedInput], stages: Vec<StageTiming>, built, skipped| {
        let mut failed = failed.to_vec();
        failed.sort();
        BuildMetadata {
            schema_version: SCHEMA_VERSION,
            builder_version: env!("CARGO_PKG_VERSION").to_string(),
            parameters: opts.params.clone(),
            hands: hands_built.clone(),
            shard: opts.shard.map(|s| (s.index, s.count)),
            started_unix,
            finished_unix: now_unix(),
            wall_seconds: wall.elapsed().as_secs_f64(),
            stages,
            units_built: built,
            units_skipped: skipped,
            failed,
        }
    };
    for (ci, part) in chunks.iter().enumerate() {
        let ctx = Ctx {
            stages,
            writer: &writer,
            hands: &hands,
            patches: &patches,
            params: &opts.params,
            timings: &timings,
            grasps: &grasps,
            stable: &stable,
            max_input_bytes: opts.max_input_bytes,
        };
        let outcomes: Vec<Result<ObjectOutcome, StoreError>> = part
            .par_iter()
            .map(|(file, name, scale, friction)| {
                let r = build_object(&ctx, file, name, *scale, *friction);
                let what = match &r {
                    Ok(ObjectOutcome::Skipped { .. }) => "unchanged".to_string(),
                    Ok(ObjectOutcome::Built { units_built, .. }) => {
                        format!("{units_built} built")
                    }
                    Ok(ObjectOutcome::Failed(f)) => format!("FAILED: {}", f.reason),
                    Err(e) => format!("store error: {e}"),
                };
                progress.object_done(done.fetch_add(1, Ordering::Relaxed) + 1, name, &what);
                r
            })
            .collect();
        let mut changed = false;
        for (o, (_, name, _, _)) in outcomes.into_iter().zip(part.iter()) {
            match o? {
                ObjectOutcome::Skipped { units } => {
                    // An unchanged object's units are skipped units too (the summary used to
                    // say "0 skipped" on a no-change rebuild because only partly rebuilt
                    // objects counted theirs).
                    skipped_objects += 1;
                    units_skipped += units;
                }
                ObjectOutcome::Built {
                    units_built: b,
                    units_skipped: s,
                } => {
                    units_built += b;
                    units_skipped += s;
                    changed |= b > 0;
                }
                ObjectOutcome::Failed(f) => {
                    // Nothing stale is served for an input that no longer builds.
                    writer.remove_object(name)?;
                    failed.push(f);
                    changed = true;
                }
            }
        }
        // A checkpoint (not after the last chunk, and only when this chunk changed anything).
        if ci + 1 < chunks.len() && changed {
            let meta = metadata(&failed, timings.snapshot(), units_built, units_skipped);
            let g = writer.commit(&meta)?;
            progress.checkpoint(g, done.load(Ordering::Relaxed));
            tracing::info!(
                "checkpoint: generation {g} after {} objects",
                done.load(Ordering::Relaxed)
            );
            writer = StoreWriter::begin(&opts.store)?;
            writer.set_keep(opts.keep);
        }
    }
    progress.finish();
    failed.sort();
    let store_id = writer.store_id().to_string();
    let generation = writer.commit(&metadata(
        &failed,
        timings.into_vec(),
        units_built,
        units_skipped,
    ))?;
    Ok(BuildSummary {
        generation,
        store_id,
        objects: work.len(),
        objects_skipped: skipped_objects,
        units_built,
        units_skipped,
        grasps: grasps.into_inner(),
        stable: stable.into_inner(),
        failed,
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}
