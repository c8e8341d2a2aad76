//! A damaged `hands` record, with the real binary: `list` and `query` serve the intact hands,
//! name the damaged one with its store, and write nothing.

use crate::common::cli::{run, stderr, stdout};
use crate::store_faults::file_states;
use graspdb_schema::StoredMesh;
use graspdb_store::{gen_file, keys, StoreWriter};
use graspdb_test_records as test_records;
use std::path::{Path, PathBuf};

/// A store of one generation (so no intact one to fall back on) with hands "duo" (the default
/// hand, first by name) and "sah", the object "mug" with 2 grasps for duo and 3 for sah, and
/// one byte of duo's hand record flipped. Returns the generation file.
fn store_with_a_damaged_hand(dir: &Path) -> PathBuf {
    let w = StoreWriter::begin(dir).unwrap();
    w.put_object(
        &test_records::object_record("mug"),
        &StoredMesh::default(),
        &[],
    )
    .unwrap();
    for (hand, n) in [("duo", 2), ("sah", 3)] {
        w.put_hand(&test_records::palm_hand(hand, &["open"]))
            .unwrap();
        let grasps = (0..n)
            .map(|_| test_records::grasp("open", true, 0.02, 0.1))
            .collect();
        w.put_results(&test_records::grasp_set("mug", hand, "open", grasps), &[])
            .unwrap();
    }
    let g = w
        .commit(&test_records::metadata(&[
            ("duo", &["open"]),
            ("sah", &["open"]),
        ]))
        .unwrap();
    let path = gen_file::file_path(dir, g);
    let span = gen_file::GenFile::read(&path)
        .unwrap()
        .record_span("hands", &keys::name("duo"))
        .unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[span.start + span.len() / 2] ^= 0x04;
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Regression: one damaged hand record made `list` fail outright, with a decode error that
/// named no store.
#[test]
fn list_survives_a_damaged_hand_record() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("s");
    let file = store_with_a_damaged_hand(&store).display().to_string();
    let s = store.to_str().unwrap();
    let before = file_states(&store);

    let out = run(&["list", "--store", s]);
    assert_eq!(out.status.code(), Some(1), "a damaged record fails list");
    let (text, e) = (stdout(&out), stderr(&out));
    assert!(text.contains("hand sah: preshapes open"), "{text}");
    assert!(!text.lines().any(|l| l.starts_with("hand duo")), "{text}");
    let line = text
        .lines()
        .find(|l| l.starts_with("damaged hand duo: "))
        .unwrap_or_else(|| panic!("no line for the damaged hand: {text}"));
    assert!(line.contains(&file) && line.contains("checksum"), "{line}");
    assert!(text.contains("object mug:"), "{text}");
    assert!(e.contains("\"duo\"") && e.contains(s), "{e}");
    assert!(e.contains(&format!("graspdb verify --store {s}")), "{e}");

    let out = run(&["list", "--store", s, "--json"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["hands"].as_array().unwrap().len(), 1);
    assert_eq!(v["hands"][0]["name"], "sah");
    let damaged = v["damaged_hands"].as_array().unwrap();
    assert_eq!(damaged.len(), 1);
    assert_eq!(damaged[0]["name"], "duo");
    let reason = damaged[0]["reason"].as_str().unwrap();
    assert!(
        reason.contains(&file) && reason.contains("`hands`"),
        "{reason}"
    );
    assert_eq!(v["objects"][0]["grasps"], 3, "the intact hand's grasps");
    assert_eq!(file_states(&store), before, "list wrote to the store");
}

/// Regression: one damaged hand record made `query` fail for every hand with a decode error
/// that named no store.
#[test]
fn query_names_the_store_when_its_hand_record_is_damaged() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("s");
    store_with_a_damaged_hand(&store);
    let s = store.to_str().unwrap();
    let before = file_states(&store);
    let query = |hand: Option<&str>| {
        let mut args = vec!["query", "--store", s, "--object", "mug", "--json"];
        if let Some(h) = hand {
            args.extend(["--hand", h]);
        }
        run(&args)
    };

    // Named, and as the default hand (the first by name): refused, not replaced by sah.
    for hand in [Some("duo"), None] {
        let out = query(hand);
        assert_eq!(out.status.code(), Some(1), "{hand:?}: {}", stderr(&out));
        assert!(
            out.stdout.is_empty(),
            "{hand:?}: printed from a damaged hand"
        );
        let e = stderr(&out);
        assert!(e.contains("hand \"duo\"") && e.contains("damaged"), "{e}");
        assert!(e.contains(&format!("graspdb verify --store {s}")), "{e}");
        let errors = e
            .lines()
            .filter(|l| l.starts_with("graspdb: error:"))
            .count();
        assert_eq!(errors, 1, "one error line: {e}");
    }

    let out = query(Some("sah"));
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["hand"], "sah");
    assert_eq!(v["grasps"].as_array().unwrap().len(), 3);
    let e = stderr(&out);
    assert!(
        e.contains("duo") && e.contains("hands"),
        "warns of the damaged hand: {e}"
    );
    assert_eq!(file_states(&store), before, "query wrote to the store");
}
