//! The build driver's bookkeeping: incremental skipping, reuse of descriptors and hand
//! patches, manifests, bad inputs, shards and merge.

use crate::build_common::*;
use graspdb_app::build::{run_build, shard::Shard};
use graspdb_store::Store;

#[test]
fn unchanged_rebuild_computes_nothing_and_changes_nothing() {
    let f = BuildFixture::new(3);
    let st = CountingStages::default();
    let s1 = f.build(&st);
    // 3 objects × 2 preshapes; one grasp per vertex (4), half of them stable.
    assert_eq!((s1.units_built, s1.units_skipped), (6, 0));
    assert_eq!((s1.grasps, s1.stable), (24, 12));
    assert_eq!(st.counts(), [3, 3, 2, 6]);
    let before = Store::open_all(&f.store).unwrap().content().unwrap();
    let s2 = f.build(&st);
    assert_eq!(
        (s2.units_built, s2.units_skipped, s2.objects_skipped),
        (0, 6, 3)
    );
    assert_eq!(st.counts(), [3, 3, 2, 6], "nothing recomputed");
    assert_eq!(s2.generation, s1.generation + 1);
    assert_eq!(
        Store::open_all(&f.store).unwrap().content().unwrap(),
        before
    );
}

/// Regression: the rebuild summary said "0 skipped" after a no-change rebuild, because a wholly
/// unchanged object did not report its skipped units (only partly rebuilt objects did).
#[test]
fn rebuild_summary_said_0_skipped_for_unchanged_objects() {
    let f = BuildFixture::new(2);
    let st = CountingStages::default();
    let s1 = f.build(&st);
    assert_eq!((s1.units_built, s1.units_skipped), (4, 0));
    let s2 = f.build(&st);
    // 2 objects × 2 preshapes, all current.
    assert_eq!(
        (s2.units_built, s2.units_skipped, s2.objects_skipped),
        (0, 4, 2)
    );
    // The metadata the store records (and `list` prints) says the same.
    let meta = Store::open(&f.store).unwrap().metadata().unwrap();
    assert_eq!((meta.units_built, meta.units_skipped), (0, 4));
}

#[test]
fn new_preshape_reuses_object_descriptors_and_changed_mesh_rebuilds_only_itself() {
    let f = BuildFixture::new(3);
    let st = CountingStages::default();
    let mut o = f.options();
    o.preshapes = vec!["open".into()];
    run_build(&o, &st).unwrap();
    assert_eq!(st.counts(), [3, 3, 1, 3]);
    // Add the second preshape: no object is loaded or described again.
    o.preshapes.clear();
    let s = run_build(&o, &st).unwrap();
    assert_eq!((s.units_built, s.units_skipped), (3, 3));
    assert_eq!(st.counts(), [3, 3, 2, 6]);
    // Change one mesh: only that object is loaded, described and planned (both preshapes).
    std::fs::write(f.objects.join("obj1.off"), tetra_off(0.2, 0.01)).unwrap();
    let s = run_build(&o, &st).unwrap();
    assert_eq!((s.units_built, s.objects_skipped), (2, 2));
    assert_eq!(s.units_skipped, 4, "2 unchanged objects × 2 preshapes");
    assert_eq!(st.counts(), [4, 4, 2, 8]);
    let store = Store::open(&f.store).unwrap();
    let rec = store.object("obj1").unwrap().unwrap();
    assert!(
        (rec.volume - 0.2f64.powi(3) / 6.0).abs() < 1e-12,
        "new mesh stored"
    );
}

#[test]
fn manifest_sets_scale_and_friction_and_rejects_bad_values() {
    let f = BuildFixture::new(2);
    std::fs::write(
        f.objects.join("objects.toml"),
        "[objects.obj0]\nlongest_side = 0.3\nfriction = 0.8\n[objects.obj1]\nscale = 2.0\n",
    )
    .unwrap();
    f.build(&CountingStages::default());
    let s = Store::open(&f.store).unwrap();
    let o0 = s.object("obj0").unwrap().unwrap();
    assert!((o0.object_scale - 0.3 / 0.05).abs() < 1e-12);
    assert_eq!(o0.friction, 0.8);
    assert_eq!(s.object("obj1").unwrap().unwrap().object_scale, 2.0);
    assert_eq!(s.object("obj1").unwrap().unwrap().friction, 0.5);
    // The stage saw μ = 0.8 for obj0 (ε = μ/100 in the test stages).
    assert!((s.grasps("obj0", "toy").unwrap()[0].epsilon - 0.008).abs() < 1e-12);

    std::fs::write(
        f.objects.join("objects.toml"),
        "[objects.obj0]\nfriction = -1\n",
    )
    .unwrap();
    let sum = f.build(&CountingStages::default());
    assert_eq!(sum.failed.len(), 1);
    assert!(sum.failed[0].file.ends_with("objects.toml"));
    assert!(
        sum.failed[0].reason.contains("friction"),
        "{:?}",
        sum.failed
    );
}

#[test]
fn broken_inputs_are_reported_and_good_ones_built() {
    let f = BuildFixture::new(2);
    let objects = &f.objects;
    std::fs::write(objects.join("empty.off"), "").unwrap();
    std::fs::write(objects.join("nan.off"), tetra_off(f64::NAN, 0.0)).unwrap();
    std::fs::write(objects.join("garbage.stl"), [0xffu8, 0, 7, 1]).unwrap();
    std::fs::write(objects.join("obj0.OFF"), tetra_off(0.1, 0.0)).unwrap();
    std::fs::write(objects.join("readme.txt"), "not a mesh").unwrap();
    let mut o = f.options();
    o.objects.push(f.dir.path().join("missing.ply"));
    let sum = run_build(&o, &CountingStages::default()).unwrap();
    let files: Vec<&str> = sum.failed.iter().map(|f| f.file.as_str()).collect();
    assert_eq!(sum.failed.len(), 5, "{:#?}", sum.failed);
    for want in [
        "empty.off",
        "nan.off",
        "garbage.stl",
        "obj0.off",
        "missing.ply",
    ] {
        assert!(
            files.iter().any(|f| f.ends_with(want)),
            "{want} in {files:?}"
        );
    }
    assert!(sum.failed.iter().all(|f| !f.reason.is_empty()));
    let s = Store::open(&f.store).unwrap();
    let names: Vec<String> = s.objects().unwrap().into_iter().map(|o| o.name).collect();
    assert_eq!(names, vec!["obj0", "obj1"]);
    assert_eq!(s.metadata().unwrap().failed, sum.failed);
}

#[test]
fn shards_partition_objects_and_merge_equals_a_single_build() {
    let t = tempfile::tempdir().unwrap();
    let (objects, hand) = fixture(t.path(), 7);
    let single = t.path().join("single");
    run_build(
        &options(&single, &objects, &hand),
        &CountingStages::default(),
    )
    .unwrap();
    let mut shard_dirs = Vec::new();
    let mut total = 0;
    for i in 0..3 {
        let dir = t.path().join(format!("shard{i}"));
        let mut o = options(&dir, &objects, &hand);
        o.shard = Some(Shard { index: i, count: 3 });
        total += run_build(&o, &CountingStages::default()).unwrap().objects;
        shard_dirs.push(dir);
    }
    assert_eq!(total, 7, "every object in exactly one shard");
    let merged = t.path().join("merged");
    let r = graspdb_store::merge(&merged, &shard_dirs).unwrap();
    assert_eq!(r.objects, 7);
    let a = Store::open_all(&single).unwrap();
    let b = Store::open_all(&merged).unwrap();
    assert_eq!(a.content().unwrap(), b.content().unwrap());
    assert_eq!(b.metadata().unwrap().shard, None);
    assert_eq!(b.metadata().unwrap().hands, a.metadata().unwrap().hands);
    // A shard given twice, a missing shard and mismatched parameters are refused.
    let twice = graspdb_store::merge(
        &t.path().join("twice"),
        &[shard_dirs[0].clone(), shard_dirs[0].clone()],
    )
    .unwrap_err();
    assert!(twice.to_string().contains("given twice"), "{twice}");
    let missing = graspdb_store::merge(&t.path().join("missing"), &shard_dirs[..2]).unwrap_err();
    assert!(missing.to_string().contains("2/3"), "{missing}");
    let mut o = options(&t.path().join("other"), &objects, &hand);
    o.params.sampling.samples = 10;
    o.shard = Some(Shard { index: 1, count: 3 });
    run_build(&o, &CountingStages::default()).unwrap();
    let e = graspdb_store::merge(
        &t.path().join("bad"),
        &[
            shard_dirs[0].clone(),
            t.path().join("other"),
            shard_dirs[2].clone(),
        ],
    )
    .unwrap_err();
    assert!(e.to_string().contains("parameters"), "{e}");
}

#[test]
fn failing_hand_patch_is_reported_and_other_preshapes_build() {
    let t = tempfile::tempdir().unwrap();
    let (objects, _) = fixture(t.path(), 1);
    let hand = t.path().join("h.toml");
    std::fs::write(
        &hand,
        HAND_TOML.replace("name = \"closed\"", "name = \"broken\""),
    )
    .unwrap();
    let store = t.path().join("store");
    let sum = run_build(
        &options(&store, &objects, &hand),
        &CountingStages::default(),
    )
    .unwrap();
    assert_eq!(sum.units_built, 1);
    assert_eq!(sum.failed.len(), 1);
    assert!(sum.failed[0].file.contains("broken"));
    let mut o = options(&store, &objects, &hand);
    o.preshapes = vec!["nope".into()];
    let e = run_build(&o, &CountingStages::default()).unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
}

/// Regression: an unknown `--hand` was refused as `--hand x: --hand "x": neither a hand file
/// nor a known hand (...)`, the prefix twice, because the build wrapped the loader's error.
#[test]
fn unknown_hand_was_named_twice_in_the_error() {
    let f = BuildFixture::new(1);
    let mut o = f.options();
    o.hands = vec!["no_such_hand".into()];
    let err = run_build(&o, &CountingStages::default())
        .unwrap_err()
        .to_string();
    assert_eq!(err.matches("--hand").count(), 1, "{err}");
    assert!(
        err.contains("no_such_hand") && err.contains("hands: "),
        "{err}"
    );
    assert!(!f.store.join("CURRENT").exists(), "nothing published");
}

/// Regression: a build that failed on its hand left the store directory it had created
/// behind (a lock file and an empty work database), so a mistyped `--hand` made a "store".
#[test]
fn failed_hand_left_an_empty_store_directory_behind() {
    let f = BuildFixture::new(1);
    let bad_file = f.dir.path().join("bad.toml");
    std::fs::write(&bad_file, "not a hand").unwrap();
    let mut o = f.options();
    // A spec that names nothing, and a hand file that does not parse.
    for spec in [bad_file.display().to_string(), "no_such_hand".to_string()] {
        o.hands = vec![spec.clone()];
        run_build(&o, &CountingStages::default()).unwrap_err();
        assert!(!f.store.exists(), "{spec}: the store directory was left");
    }
    // A store that existed before is left as it was.
    f.build(&CountingStages::default());
    let before = Store::open_all(&f.store).unwrap().content().unwrap();
    run_build(&o, &CountingStages::default()).unwrap_err();
    assert_eq!(
        Store::open_all(&f.store).unwrap().content().unwrap(),
        before
    );
}
