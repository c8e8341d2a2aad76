//! Every record type written through `StoreWriter` reads back equal through `Store`.

use crate::common::*;
use graspdb_store::{Store, StoreError, StoreWriter};

#[test]
fn every_tree_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    assert_eq!(g, 1);
    let s = Store::open_all(dir.path()).unwrap();
    assert_eq!(s.generation(), 1);
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(1));
    assert_eq!(s.hands().unwrap(), vec![hand("sah")]);
    let names: Vec<String> = s.objects().unwrap().into_iter().map(|o| o.name).collect();
    assert_eq!(
        names,
        vec!["box", "mug"],
        "objects come back sorted by name"
    );
    assert_eq!(s.object("mug").unwrap(), Some(object("mug", 5).0));
    assert_eq!(s.object_mesh("mug").unwrap(), Some(object("mug", 5).1));
    assert_eq!(s.object_patches("mug").unwrap(), object("mug", 5).2);
    assert_eq!(s.hand_patches().unwrap(), vec![hand_patch("sah", "open")]);
    // Grasps of all preshapes, preshape-name order ("closed" < "open").
    let mut want = set("mug", "sah", "closed", 2).grasps;
    want.extend(set("mug", "sah", "open", 2).grasps);
    assert_eq!(s.grasps("mug", "sah").unwrap(), want);
    assert_eq!(
        s.placements("box", "sah", "open").unwrap(),
        vec![placement(0), placement(1)]
    );
    assert_eq!(s.metadata().unwrap(), metadata());
    assert!(s.grasps("mug", "nohand").unwrap().is_empty());
    assert!(
        s.grasps("mu", "sah").unwrap().is_empty(),
        "prefix scans are exact"
    );
    assert_eq!(s.object_mesh("cup").unwrap(), None);
}

#[test]
fn writer_reads_its_own_records_and_seeds_from_previous() {
    let dir = sample_store();
    let w = StoreWriter::begin(dir.path()).unwrap();
    assert_eq!(w.generation(), 2);
    assert_eq!(w.previous_generation(), Some(1));
    assert_eq!(w.previous_metadata(), Some(&metadata()));
    assert_eq!(w.hand("sah").unwrap(), Some(hand("sah")));
    assert_eq!(w.object_patches("mug").unwrap(), Some(object("mug", 5).2));
    assert_eq!(w.results_hash("mug", "sah", "open").unwrap(), Some(99));
    assert_eq!(w.results_hash("mug", "sah", "wide").unwrap(), None);
    // Replacing an object with fewer descriptors leaves none of the old ones behind.
    let (rec, mesh, d) = object("mug", 2);
    w.put_object(&rec, &mesh, &d).unwrap();
    w.remove_object("box").unwrap();
    w.commit(&metadata()).unwrap();
    let s = Store::open_all(dir.path()).unwrap();
    assert_eq!(s.object_patches("mug").unwrap().len(), 2);
    assert_eq!(s.objects().unwrap().len(), 1);
    assert!(s.grasps("box", "sah").unwrap().is_empty());
    assert_eq!(
        s.grasps("mug", "sah").unwrap().len(),
        4,
        "mug's grasps were seeded"
    );
}

/// Regression: a store path that is a file was refused as "the directory does not exist" by
/// readers and as "File exists (os error 17)" by the writer.
#[test]
fn a_file_given_as_the_store_was_called_missing() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("store.txt");
    std::fs::write(&file, "not a store").unwrap();
    for e in [
        Store::open(&file).unwrap_err(),
        graspdb_store::StoreWriter::begin(&file).err().unwrap(),
        graspdb_store::verify::verify_store(&file).unwrap_err(),
    ] {
        assert!(matches!(e, StoreError::NotADirectory { .. }), "{e}");
        assert!(e.to_string().contains("is not a directory"), "{e}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a store");
}

#[test]
fn missing_store_and_empty_dir_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope");
    let e = Store::open(&missing).unwrap_err();
    assert!(matches!(e, StoreError::NotFound { .. }), "{e}");
    assert!(e.to_string().contains(&missing.display().to_string()));
    assert!(matches!(
        Store::current_generation_id(&missing),
        Err(StoreError::NotFound { .. })
    ));
    let e = Store::open(dir.path()).unwrap_err();
    assert!(matches!(e, StoreError::NoGeneration { .. }), "{e}");
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), None);
}

#[test]
fn second_writer_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let _w = StoreWriter::begin(dir.path()).unwrap();
    let e = StoreWriter::begin(dir.path()).unwrap_err();
    assert!(matches!(e, StoreError::Busy { .. }), "{e}");
}

/// Two builds of the same inputs differ only in how long they took: `content` (what resumed,
/// merged and sharded builds are compared by) must call them equal, and `verified_payloads`
/// (what `merge` copies) must keep the timings. Regression: adding per-object timings made
/// every kill-9, checkpoint and shard comparison fail.
#[test]
fn content_ignores_build_timings_and_payloads_keep_them() {
    let write = |dir: &std::path::Path, seconds: f64| {
        let w = StoreWriter::begin(dir).unwrap();
        w.put_hand(&hand("sah")).unwrap();
        let (mut rec, mesh, d) = object("mug", 5);
        rec.timings.descriptors = seconds;
        w.put_object(&rec, &mesh, &d).unwrap();
        let mut s = set("mug", "sah", "open", 2);
        s.timings.final_configuration = 2.0 * seconds;
        s.timings.candidates = 7;
        w.put_results(&s, &[placement(0)]).unwrap();
        w.commit(&metadata()).unwrap();
    };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write(a.path(), 0.25);
    write(b.path(), 0.5);
    let (a, b) = (
        Store::open(a.path()).unwrap(),
        Store::open(b.path()).unwrap(),
    );
    assert_eq!(a.content().unwrap(), b.content().unwrap());
    assert_ne!(
        a.verified_payloads().unwrap(),
        b.verified_payloads().unwrap()
    );
    assert_eq!(a.object("mug").unwrap().unwrap().timings.descriptors, 0.25);
    let sets = a.grasp_sets("mug", "sah").unwrap();
    assert_eq!(sets[0].timings.final_configuration, 0.5);
    assert_eq!(sets[0].timings.candidates, 7);
}
