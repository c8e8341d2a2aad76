//! Generations: only complete ones are visible, leftovers are cleaned, old ones are pruned,
//! and the pointer switch is atomic.

mod common;
use common::*;
use graspdb_store::{generation, Store, StoreWriter};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The text of a CURRENT pointer to generation `g` at this build's schema version.
fn pointer(g: u64) -> String {
    format!(
        "generation {g}\nschema {}\n",
        graspdb_schema::SCHEMA_VERSION
    )
}

#[test]
fn uncommitted_generation_is_invisible_and_cleaned_up() {
    let dir = tempfile::tempdir().unwrap();
    build_sample(dir.path());
    {
        let w = StoreWriter::begin(dir.path()).unwrap();
        assert_eq!(w.generation(), 2);
        w.remove_object("mug").unwrap();
        // Dropped without commit: a killed build.
    }
    assert!(generation::generation_dir(dir.path(), 2).is_dir());
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(s.generation(), 1);
    assert_eq!(s.objects().unwrap().len(), 2);
    let w = StoreWriter::begin(dir.path()).unwrap();
    assert_eq!(
        w.generation(),
        3,
        "a fresh number, never the killed build's"
    );
    assert!(!generation::generation_dir(dir.path(), 2).exists());
    assert_eq!(w.object_names().unwrap(), vec!["box", "mug"]);
    w.abort().unwrap();
    assert_eq!(generation::list_generations(dir.path()).unwrap(), vec![1]);
}

#[test]
fn prune_keeps_the_newest_n() {
    let dir = tempfile::tempdir().unwrap();
    for i in 1..=5u64 {
        let mut w = StoreWriter::begin(dir.path()).unwrap();
        w.set_keep(3);
        w.put_hand(&hand(&format!("h{i}"))).unwrap();
        assert_eq!(w.commit(&metadata()).unwrap(), i);
    }
    assert_eq!(
        generation::list_generations(dir.path()).unwrap(),
        vec![3, 4, 5]
    );
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(s.generation(), 5);
    assert_eq!(
        s.hands().unwrap().len(),
        5,
        "each generation carries the previous records"
    );
}

#[test]
fn stale_temp_pointer_is_ignored() {
    let dir = tempfile::tempdir().unwrap();
    build_sample(dir.path());
    // A build killed between writing CURRENT.tmp and the rename.
    std::fs::write(dir.path().join("CURRENT.tmp"), "generation 9\nsch").unwrap();
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(1));
    assert_eq!(Store::open(dir.path()).unwrap().generation(), 1);
    build_sample(dir.path());
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(2));
    assert!(!dir.path().join("CURRENT.tmp").exists());
}

#[test]
fn pointer_to_missing_or_incomplete_generation_is_an_error_not_an_empty_store() {
    let dir = tempfile::tempdir().unwrap();
    build_sample(dir.path());
    std::fs::write(dir.path().join("CURRENT"), pointer(8)).unwrap();
    assert!(matches!(
        Store::open(dir.path()),
        Err(graspdb_store::StoreError::BadPointer { .. })
    ));
    assert!(
        !generation::generation_dir(dir.path(), 8).exists(),
        "sled must not create it"
    );
    // A generation without its completion marker (pointer forced to an unfinished one).
    std::fs::write(dir.path().join("CURRENT"), pointer(1)).unwrap();
    {
        let w = StoreWriter::begin(dir.path()).unwrap();
        assert_eq!(w.generation(), 2);
    }
    std::fs::write(dir.path().join("CURRENT"), pointer(2)).unwrap();
    assert!(matches!(
        Store::open(dir.path()),
        Err(graspdb_store::StoreError::Incomplete { .. })
    ));
}

#[test]
fn readers_racing_commits_always_see_a_complete_generation() {
    let dir = tempfile::tempdir().unwrap();
    build_sample(dir.path());
    let stop = Arc::new(AtomicBool::new(false));
    let reader = {
        let (dir, stop) = (dir.path().to_path_buf(), stop.clone());
        std::thread::spawn(move || {
            let mut last = 0;
            let mut opens = 0;
            while !stop.load(Ordering::Relaxed) {
                let g = Store::current_generation_id(&dir).unwrap().unwrap();
                assert!(g >= last, "generation went backwards");
                last = g;
                let s = Store::open(&dir).unwrap();
                assert!(s.generation() >= g);
                assert_eq!(s.objects().unwrap().len(), 2);
                s.metadata().unwrap();
                opens += 1;
                // A real reader (the query server) reopens only when the pointer changes;
                // pause so this one does not hold the generation's lock continuously.
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            opens
        })
    };
    for _ in 0..6 {
        build_sample(dir.path());
    }
    stop.store(true, Ordering::Relaxed);
    let opens = reader.join().unwrap();
    assert!(opens > 0);
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(7));
}
