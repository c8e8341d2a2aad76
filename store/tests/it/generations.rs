//! Generations: only published ones are visible, leftovers are cleaned, old ones are pruned,
//! the pointer switch is atomic, and a missing pointer or generation falls back.

use crate::common::*;
use graspdb_store::{generation, Store, StoreWriter};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The generations the store's folder holds, oldest first.
fn generations(dir: &std::path::Path) -> Vec<u64> {
    generation::list_generations(dir).unwrap()
}

#[test]
fn uncommitted_generation_is_invisible_and_cleaned_up() {
    let dir = sample_store();
    {
        let w = StoreWriter::begin(dir.path()).unwrap();
        assert_eq!(w.generation(), 2);
        w.remove_object("mug").unwrap();
        // Dropped without commit: a killed build.
    }
    assert!(generation::work_dir(dir.path()).is_dir());
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(s.generation(), 1);
    assert_eq!(s.objects().unwrap().len(), 2);
    let w = StoreWriter::begin(dir.path()).unwrap();
    assert_eq!(
        w.generation(),
        2,
        "nothing of the killed build was published"
    );
    assert_eq!(w.object_names().unwrap(), vec!["box", "mug"]);
    w.abort().unwrap();
    assert_eq!(generations(dir.path()), vec![1]);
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
    assert_eq!(generations(dir.path()), vec![3, 4, 5]);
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
    let dir = sample_store();
    // A build killed between writing CURRENT.tmp and the rename.
    std::fs::write(dir.path().join("CURRENT.tmp"), "generation 9\nsch").unwrap();
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(1));
    assert_eq!(Store::open(dir.path()).unwrap().generation(), 1);
    build_sample(dir.path());
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(2));
    assert!(!dir.path().join("CURRENT.tmp").exists());
}

#[test]
fn pointer_to_a_missing_generation_falls_back_to_the_newest_intact_one() {
    let dir = sample_store();
    let text = pointer_text(dir.path(), 8, graspdb_schema::SCHEMA_VERSION);
    std::fs::write(dir.path().join("CURRENT"), text).unwrap();
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(s.generation(), 1);
    assert!(s.fallback_note().unwrap().contains("generation 8"));
    // A missing CURRENT, or one that does not parse: the same.
    std::fs::remove_file(dir.path().join("CURRENT")).unwrap();
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(s.generation(), 1);
    assert!(s.fallback_note().unwrap().contains("CURRENT is missing"));
    std::fs::write(dir.path().join("CURRENT"), "generation 1\nsch").unwrap();
    assert_eq!(Store::open(dir.path()).unwrap().generation(), 1);
    // The next build publishes generation 2 and keeps 1.
    assert_eq!(build_sample(dir.path()), 2);
    assert_eq!(generations(dir.path()), vec![1, 2]);
}

#[test]
fn truncated_generation_file_is_damage_not_an_empty_store() {
    let dir = sample_store();
    let g = build_sample(dir.path());
    let path = graspdb_store::gen_file::file_path(dir.path(), g);
    let len = std::fs::metadata(&path).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&path)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let e = graspdb_store::gen_file::GenFile::read(&path).unwrap_err();
    assert!(
        matches!(e, graspdb_store::StoreError::Unreadable { .. }),
        "{e}"
    );
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(s.generation(), 1);
    assert_eq!(s.objects().unwrap().len(), 2);
    // The writer starts from generation 1 and publishes 3; the unreadable 2 is pruned.
    assert_eq!(build_sample(dir.path()), 3);
    assert_eq!(generations(dir.path()), vec![1, 3]);
}

#[test]
fn readers_racing_commits_always_see_a_complete_generation() {
    let dir = sample_store();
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
                assert!(s.fallback_note().is_none(), "{:?}", s.fallback_note());
                opens += 1;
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
