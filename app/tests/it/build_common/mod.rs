//! Small deterministic stages for testing the build driver's scheduling and bookkeeping (not
//! the geometry: that has its own tests). Objects are ASCII OFF files parsed here; a
//! "descriptor" is taken per vertex and a "grasp" per descriptor, so expected counts are
//! known exactly. Calls are counted to check what the incremental build recomputes.

use graspdb_app::build::stages::{
    ObjectFile, PlanOutput, PlanUnit, PreparedObject, ScaleSpec, Stages,
};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::store_records::HandPatchRecord;
use graspdb_schema::*;
use nalgebra::Point3;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Default)]
pub struct CountingStages {
    pub loads: AtomicUsize,
    pub describes: AtomicUsize,
    pub hand_patches: AtomicUsize,
    pub plans: AtomicUsize,
    /// Milliseconds each plan sleeps (to give the kill test moments to hit).
    pub plan_sleep_ms: u64,
}

impl CountingStages {
    pub fn counts(&self) -> [usize; 4] {
        [
            self.loads.load(Ordering::SeqCst),
            self.describes.load(Ordering::SeqCst),
            self.hand_patches.load(Ordering::SeqCst),
            self.plans.load(Ordering::SeqCst),
        ]
    }
}

type Parsed = (Vec<Point3<f64>>, Vec<[u32; 3]>);

fn parse_off(text: &str) -> Result<Parsed, String> {
    let mut it = text.split_whitespace();
    if it.next() != Some("OFF") {
        return Err("not an OFF file".into());
    }
    let mut num = || -> Result<f64, String> {
        it.next()
            .ok_or_else(|| "truncated".to_string())?
            .parse::<f64>()
            .map_err(|e| e.to_string())
    };
    let (v, f, _) = (num()? as usize, num()? as usize, num()?);
    let mut pts = Vec::new();
    for _ in 0..v {
        let p = Point3::new(num()?, num()?, num()?);
        if !p.coords.iter().all(|c| c.is_finite()) {
            return Err("non-finite coordinate".into());
        }
        pts.push(p);
    }
    let mut tris = Vec::new();
    for _ in 0..f {
        if num()? as usize != 3 {
            return Err("only triangles".into());
        }
        let t = [num()? as u32, num()? as u32, num()? as u32];
        if t.iter().any(|&i| i as usize >= v) {
            return Err("index out of range".into());
        }
        tris.push(t);
    }
    if tris.is_empty() {
        return Err("no faces".into());
    }
    Ok((pts, tris))
}

pub fn descriptor(vertex: u32, p: [f64; 3], si: f64) -> PatchDescriptor {
    PatchDescriptor {
        vertex,
        position: p,
        frame: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        kappa_min: 0.0,
        kappa_max: 0.0,
        shape_index: si,
        curvedness: 0.0,
        symmetry_distance: 0.0,
        umbilic: true,
        circles: 1,
        points: 1,
        normal_variation: vec![1.0],
        circle_complete: vec![true],
    }
}

impl Stages for CountingStages {
    fn load_hand(&self, _path: &Path, text: &str) -> Result<HandModel, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    fn load_object(&self, file: &ObjectFile<'_>) -> Result<PreparedObject, String> {
        let (path, bytes, scale) = (file.path, file.bytes, file.scale);
        self.loads.fetch_add(1, Ordering::SeqCst);
        let text =
            std::str::from_utf8(bytes).map_err(|_| format!("{}: not text", path.display()))?;
        let (mut pts, tris) = parse_off(text).map_err(|e| format!("{}: {e}", path.display()))?;
        let f = match scale {
            ScaleSpec::Factor(f) => f,
            ScaleSpec::LongestSide(l) => {
                let ext = (0..3)
                    .map(|k| {
                        let (lo, hi) = pts.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                            (lo.min(p[k]), hi.max(p[k]))
                        });
                        hi - lo
                    })
                    .fold(0.0, f64::max);
                l / ext
            }
        };
        for p in &mut pts {
            *p *= f;
        }
        Ok(PreparedObject {
            mesh: SurfaceMesh::new(pts, tris),
            object_scale: f,
            closed: true,
            warnings: vec![],
        })
    }

    fn describe_object(
        &self,
        o: &PreparedObject,
        _params: &BuildParameters,
    ) -> Result<Vec<PatchDescriptor>, String> {
        self.describes.fetch_add(1, Ordering::SeqCst);
        Ok(o.mesh
            .positions
            .iter()
            .enumerate()
            .map(|(i, p)| descriptor(i as u32, [p.x, p.y, p.z], p.z.tanh()))
            .collect())
    }

    fn hand_patch(
        &self,
        hand: &HandModel,
        preshape: &str,
        _params: &BuildParameters,
    ) -> Result<HandPatchRecord, String> {
        self.hand_patches.fetch_add(1, Ordering::SeqCst);
        if preshape == "broken" {
            return Err("hand mesh is not closed".into());
        }
        Ok(HandPatchRecord {
            hand: hand.name.clone(),
            preshape: preshape.to_string(),
            descriptor: descriptor(0, [0.0; 3], preshape.len() as f64 / 10.0),
            mesh_vertices: 0,
            mesh_faces: 0,
            input_hash: 0,
        })
    }

    fn plan(&self, unit: &PlanUnit<'_>) -> Result<PlanOutput, String> {
        let (descriptors, patch, params) = (unit.descriptors, unit.hand_patch, unit.params);
        self.plans.fetch_add(1, Ordering::SeqCst);
        if self.plan_sleep_ms > 0 {
            std::thread::sleep(std::time::Duration::from_millis(self.plan_sleep_ms));
        }
        let placements: Vec<HandPlacement> = descriptors
            .iter()
            .map(|d| HandPlacement {
                sample: d.vertex,
                pose: Pose {
                    translation: d.position,
                    rotation: [0.0, 0.0, 0.0, 1.0],
                },
                dissimilarity: (d.shape_index - patch.descriptor.shape_index).abs(),
                shape_index: d.shape_index,
                symmetry_distance: 0.0,
            })
            .collect();
        let grasps = placements
            .iter()
            .enumerate()
            .map(|(rank, p)| Grasp {
                preshape: patch.preshape.clone(),
                placement_rank: rank as u32,
                sample: p.sample,
                pose: p.pose,
                joints: vec![],
                dissimilarity: p.dissimilarity,
                epsilon: params.stability.friction * 0.01,
                stable: p.sample % 2 == 0,
                contacts: vec![],
                bodies: vec![],
            })
            .collect();
        Ok(PlanOutput {
            placements,
            grasps,
            reasons: vec![],
            timings: Default::default(),
        })
    }
}

/// A tetrahedron OFF scaled by `s` and shifted by `dz` (4 vertices, 4 faces).
pub fn tetra_off(s: f64, dz: f64) -> String {
    format!(
        "OFF\n4 4 0\n0 0 {dz}\n{s} 0 {dz}\n0 {s} {dz}\n0 0 {}\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
        dz + s
    )
}

pub const HAND_TOML: &str = r#"
name = "toy"
root = "palm"
joints = []
fingers = []
[[links]]
name = "palm"
[[preshapes]]
name = "open"
joints = {}
[[preshapes]]
name = "closed"
joints = {}
[contact_zone]
link = "palm"
point = [0.0, 0.0, 0.0]
palmar = [0.0, 0.0, 1.0]
"#;

/// A temporary folder holding `n` objects (`objects/`), the toy hand (`toy.toml`) and the path
/// of a store not yet built (`store/`): the set-up of most build tests.
pub struct BuildFixture {
    /// Removed when the fixture is dropped.
    pub dir: tempfile::TempDir,
    pub objects: PathBuf,
    pub hand: PathBuf,
    pub store: PathBuf,
}

impl BuildFixture {
    pub fn new(n: usize) -> BuildFixture {
        let dir = tempfile::tempdir().unwrap();
        let (objects, hand) = fixture(dir.path(), n);
        let store = dir.path().join("store");
        BuildFixture {
            dir,
            objects,
            hand,
            store,
        }
    }

    /// [`options`] that build the objects with the toy hand into the store.
    pub fn options(&self) -> graspdb_app::build::BuildOptions {
        options(&self.store, &self.objects, &self.hand)
    }

    /// One build with [`BuildFixture::options`].
    pub fn build(&self, stages: &dyn Stages) -> graspdb_app::build::BuildSummary {
        graspdb_app::build::run_build(&self.options(), stages).unwrap()
    }
}

/// Writes `n` objects and the hand into `root`; returns (objects dir, hand file).
pub fn fixture(root: &Path, n: usize) -> (PathBuf, PathBuf) {
    let objects = root.join("objects");
    std::fs::create_dir_all(&objects).unwrap();
    for i in 0..n {
        std::fs::write(
            objects.join(format!("obj{i}.off")),
            tetra_off(0.05 + 0.01 * i as f64, 0.0),
        )
        .unwrap();
    }
    let hand = root.join("toy.toml");
    std::fs::write(&hand, HAND_TOML).unwrap();
    (objects, hand)
}

pub fn options(store: &Path, objects: &Path, hand: &Path) -> graspdb_app::build::BuildOptions {
    graspdb_app::build::BuildOptions {
        store: store.to_path_buf(),
        objects: vec![objects.to_path_buf()],
        hands: vec![hand.display().to_string()],
        default_hand: None,
        preshapes: vec![],
        params: BuildParameters::default(),
        longest_side: None,
        shard: None,
        keep: 2,
        checkpoint_every: None,
        unit: 1.0,
        max_input_bytes: graspdb_app::build::DEFAULT_MAX_INPUT_BYTES,
    }
}
