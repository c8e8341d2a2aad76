//! Intermediate checkpoints (`BuildOptions::checkpoint_every`): a build that dies after some
//! chunks keeps their work; the next build does only the rest and equals a clean build.

use crate::build_common::*;
use graspdb_app::build::stages::{ObjectFile, PlanOutput, PlanUnit, PreparedObject, Stages};
use graspdb_app::build::{run_build, BuildOptions};
use graspdb_schema::store_records::HandPatchRecord;
use graspdb_schema::{BuildParameters, HandModel, PatchDescriptor};
use graspdb_store::Store;
use std::path::{Path, PathBuf};

/// The counting stages, but the process "dies" (panics) when it loads `crash_on`.
struct Crashing {
    inner: CountingStages,
    crash_on: &'static str,
}

impl Stages for Crashing {
    fn load_hand(&self, path: &Path, text: &str) -> Result<HandModel, String> {
        self.inner.load_hand(path, text)
    }
    fn load_object(&self, file: &ObjectFile<'_>) -> Result<PreparedObject, String> {
        if file.path.file_name().is_some_and(|n| n == self.crash_on) {
            panic!("simulated crash while loading {}", file.path.display());
        }
        self.inner.load_object(file)
    }
    fn describe_object(
        &self,
        o: &PreparedObject,
        p: &BuildParameters,
    ) -> Result<Vec<PatchDescriptor>, String> {
        self.inner.describe_object(o, p)
    }
    fn hand_patch(
        &self,
        h: &HandModel,
        preshape: &str,
        p: &BuildParameters,
    ) -> Result<HandPatchRecord, String> {
        self.inner.hand_patch(h, preshape, p)
    }
    fn plan(&self, unit: &PlanUnit<'_>) -> Result<PlanOutput, String> {
        self.inner.plan(unit)
    }
}

/// A [`fixture`] of `n` objects under `root` and the options that build it into `root/store`
/// with a checkpoint every 2 changed objects: (objects, hand, store, options).
fn checkpointing_every_2(root: &Path, n: usize) -> (PathBuf, PathBuf, PathBuf, BuildOptions) {
    let (objects, hand) = fixture(root, n);
    let store = root.join("store");
    let mut o = options(&store, &objects, &hand);
    o.checkpoint_every = Some(2);
    (objects, hand, store, o)
}

#[test]
fn build_dying_in_third_chunk_keeps_two_checkpoints_and_resumes_from_them() {
    let t = tempfile::tempdir().unwrap();
    let (objects, hand, store, o) = checkpointing_every_2(t.path(), 6);
    let crashing = Crashing {
        inner: CountingStages::default(),
        crash_on: "obj4.off",
    };
    // Chunks in input order: [obj0, obj1], [obj2, obj3], [obj4, obj5]; obj4 dies.
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_build(&o, &crashing)));
    assert!(r.is_err(), "the simulated crash happened");
    // Two checkpoints were committed, each a complete store of the objects done so far.
    assert_eq!(Store::current_generation_id(&store).unwrap(), Some(2));
    let s = Store::open_all(&store).unwrap();
    s.verify().unwrap();
    let names: Vec<String> = s.objects().unwrap().into_iter().map(|o| o.name).collect();
    assert_eq!(names, ["obj0", "obj1", "obj2", "obj3"]);
    for n in &names {
        assert_eq!(
            s.grasp_sets(n, "toy").unwrap().len(),
            2,
            "{n}: both preshapes"
        );
    }
    let meta = s.metadata().unwrap();
    assert_eq!((meta.units_built, meta.units_skipped), (4 * 2, 0));

    // The next build (no crash) loads, describes and plans only obj4 and obj5.
    let st = CountingStages::default();
    let sum = run_build(&o, &st).unwrap();
    assert_eq!(
        st.counts(),
        [2, 2, 0, 4],
        "loads, describes, hand patches, plans"
    );
    assert_eq!((sum.units_built, sum.units_skipped), (4, 8));
    assert!(sum.generation > 2);

    // The result equals a clean build without checkpoints.
    let clean = t.path().join("clean");
    run_build(
        &options(&clean, &objects, &hand),
        &CountingStages::default(),
    )
    .unwrap();
    assert_eq!(
        Store::open_all(&store).unwrap().content().unwrap(),
        Store::open_all(&clean).unwrap().content().unwrap()
    );
}

#[test]
fn checkpoints_commit_one_generation_per_changed_chunk() {
    let t = tempfile::tempdir().unwrap();
    let (objects, _, _, mut o) = checkpointing_every_2(t.path(), 5);
    o.keep = 10;
    // Chunks [0,1], [2,3], [4]: two checkpoints and the final commit.
    let s = run_build(&o, &CountingStages::default()).unwrap();
    assert_eq!(s.generation, 3);
    // Unchanged: no checkpoint, only the final commit.
    let s = run_build(&o, &CountingStages::default()).unwrap();
    assert_eq!(s.generation, 4);
    assert_eq!((s.units_built, s.units_skipped), (0, 10));
    // Change obj3 only: chunk [2,3] changed, so a checkpoint after it, then the final one.
    std::fs::write(objects.join("obj3.off"), tetra_off(0.3, 0.02)).unwrap();
    let s = run_build(&o, &CountingStages::default()).unwrap();
    assert_eq!(s.generation, 6);
    assert_eq!((s.units_built, s.units_skipped), (2, 8));
}
