//! One damaged record, with the real binary: a `hands`, `objects` or `grasps` record. `list` and
//! `query` serve everything intact, name the damaged record with its store, and write nothing.

use crate::common::cli::{run, stderr, stdout};
use crate::common::test_store::put_objects;
use crate::store_faults::file_states;
use graspdb_store::{gen_file, keys, StoreWriter};
use graspdb_test_records as test_records;
use std::path::{Path, PathBuf};

/// A store of one generation (so no intact one to fall back on) with hands "duo" (the default
/// hand, first by name) and "sah", the objects "cup" and "mug" with 2 grasps each for duo and
/// 3 for sah, and one byte of the record `key` of `tree` flipped. Returns the generation file.
fn store_with_a_damaged_record(dir: &Path, tree: &str, key: &[u8]) -> PathBuf {
    let w = StoreWriter::begin(dir).unwrap();
    put_objects(&w, &["cup", "mug"]);
    for (hand, n) in [("duo", 2), ("sah", 3)] {
        w.put_hand(&test_records::palm_hand(hand, &["open"]))
            .unwrap();
        for object in ["cup", "mug"] {
            let grasps = (0..n)
                .map(|_| test_records::grasp("open", true, 0.02, 0.1))
                .collect();
            w.put_results(&test_records::grasp_set(object, hand, "open", grasps), &[])
                .unwrap();
        }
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
        .record_span(tree, key)
        .unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[span.start + span.len() / 2] ^= 0x04;
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The store of [`store_with_a_damaged_record`] with duo's hand record damaged.
fn store_with_a_damaged_hand(dir: &Path) -> PathBuf {
    store_with_a_damaged_record(dir, "hands", &keys::name("duo"))
}

/// `list --store s` and `list --store s --json` (parsed), each checked to exit 1 (damage) with
/// stderr naming the store and suggesting verify.
fn list_damaged(s: &str) -> (String, String, serde_json::Value) {
    let out = run(&["list", "--store", s]);
    assert_eq!(out.status.code(), Some(1), "a damaged record fails list");
    let (text, e) = (stdout(&out), stderr(&out));
    assert!(e.contains(s), "{e}");
    assert!(e.contains(&format!("graspdb verify --store {s}")), "{e}");
    let out = run(&["list", "--store", s, "--json"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    (text, e, serde_json::from_slice(&out.stdout).unwrap())
}

/// The one entry of list JSON's `field` (a damaged-records list), its reason checked to name
/// `tree` and `file`.
fn only_damaged<'v>(
    v: &'v serde_json::Value,
    field: &str,
    tree: &str,
    file: &str,
) -> &'v serde_json::Value {
    let damaged = v[field].as_array().unwrap();
    assert_eq!(damaged.len(), 1, "{field}: {damaged:?}");
    let reason = damaged[0]["reason"].as_str().unwrap();
    assert!(reason.contains(file), "{reason}");
    assert!(reason.contains(&format!("`{tree}`")), "{reason}");
    &damaged[0]
}

/// The line of `text` that starts with `prefix`.
fn line_of<'t>(text: &'t str, prefix: &str) -> &'t str {
    text.lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starting {prefix:?}: {text}"))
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

    let (text, e, v) = list_damaged(s);
    assert!(text.contains("hand sah: preshapes open"), "{text}");
    assert!(!text.lines().any(|l| l.starts_with("hand duo")), "{text}");
    let line = line_of(&text, "damaged hand duo: ");
    assert!(line.contains(&file) && line.contains("checksum"), "{line}");
    assert!(text.contains("object mug:"), "{text}");
    assert!(e.contains("\"duo\""), "{e}");

    assert_eq!(v["hands"].as_array().unwrap().len(), 1);
    assert_eq!(v["hands"][0]["name"], "sah");
    assert_eq!(
        only_damaged(&v, "damaged_hands", "hands", &file)["name"],
        "duo"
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
        if hand.is_none() {
            // Regression: the refusal did not say the damaged hand was the default one, nor
            // which hand to pass instead.
            assert!(e.contains("default hand \"duo\""), "{e}");
            assert!(e.contains("--hand <one of: sah>"), "{e}");
        }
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

/// Regression: one damaged object record made `list` fail outright (`Store::objects`), listing
/// nothing.
#[test]
fn list_survives_a_damaged_object_record() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("s");
    let file = store_with_a_damaged_record(&store, "objects", &keys::name("cup"));
    let (file, s) = (file.display().to_string(), store.to_str().unwrap());
    let before = file_states(&store);

    let (text, e, v) = list_damaged(s);
    assert!(text.contains("hand duo: preshapes open"), "{text}");
    assert!(text.contains("object mug:"), "{text}");
    assert!(!text.lines().any(|l| l.starts_with("object cup")), "{text}");
    let line = line_of(&text, "damaged object cup: ");
    assert!(line.contains(&file) && line.contains("checksum"), "{line}");
    assert!(e.contains("object \"cup\""), "{e}");

    let objects = v["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 1);
    assert_eq!(objects[0]["name"], "mug");
    assert_eq!(objects[0]["grasps"], 5, "both intact hands' grasps");
    assert_eq!(
        only_damaged(&v, "damaged_objects", "objects", &file)["name"],
        "cup"
    );
    assert_eq!(v["damaged_hands"].as_array().unwrap().len(), 0);
    assert_eq!(v["damaged_grasp_sets"].as_array().unwrap().len(), 0);
    assert_eq!(file_states(&store), before, "list wrote to the store");
}

/// Regression: `query --object` of a damaged object record failed with a bare decode error
/// (no store, no next step), and a misspelt name failed on the damaged record
/// (`Store::objects`) instead of getting a hint. A query of another object said nothing of
/// the damaged one.
#[test]
fn query_refuses_a_damaged_object_by_name_and_serves_the_others() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("s");
    store_with_a_damaged_record(&store, "objects", &keys::name("cup"));
    let s = store.to_str().unwrap();
    let before = file_states(&store);
    let query = |object: &str| run(&["query", "--store", s, "--object", object, "--json"]);

    let out = query("cup");
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(out.stdout.is_empty(), "printed from a damaged object");
    let e = stderr(&out);
    let errors: Vec<&str> = e
        .lines()
        .filter(|l| l.starts_with("graspdb: error:"))
        .collect();
    assert_eq!(errors.len(), 1, "one error line: {e}");
    let line = errors[0];
    assert!(
        line.contains("object \"cup\"") && line.contains(s),
        "{line}"
    );
    assert!(line.contains("damaged"), "{line}");
    assert!(
        line.contains(&format!("graspdb verify --store {s}")),
        "{line}"
    );

    let out = query("mug");
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["grasps"].as_array().unwrap().len(), 2, "duo, the default");
    // The damaged other object is named, as damaged hands and grasp sets are.
    let e = stderr(&out);
    let warning = line_of(&e, "graspdb query: warning: object \"cup\"");
    assert!(warning.contains("damaged and not served"), "{warning}");

    let out = query("mugg");
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("did you mean: mug"), "{e}");
    assert_eq!(file_states(&store), before, "query wrote to the store");
}

/// Regression: one damaged grasp record made `list` fail outright, printing nothing.
#[test]
fn list_survives_a_damaged_grasp_record() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("s");
    let key = keys::object_hand_preshape("cup", "sah", "open");
    let file = store_with_a_damaged_record(&store, "grasps", &key);
    let (file, s) = (file.display().to_string(), store.to_str().unwrap());
    let before = file_states(&store);

    let (text, e, v) = list_damaged(s);
    assert!(text.contains("hand sah: preshapes open"), "{text}");
    assert!(text.contains("object cup:"), "{text}");
    assert!(text.contains("object mug:"), "{text}");
    let line = line_of(&text, "damaged grasp set (cup, sah, open): ");
    assert!(line.contains(&file) && line.contains("checksum"), "{line}");
    assert!(e.contains("(cup, sah, open)"), "{e}");

    let objects = v["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 2);
    assert_eq!(
        (&objects[0]["name"], &objects[0]["grasps"]),
        (&"cup".into(), &2.into()),
        "only duo's grasps of cup are intact"
    );
    assert_eq!(objects[1]["grasps"], 5);
    let d = only_damaged(&v, "damaged_grasp_sets", "grasps", &file);
    assert_eq!(
        (&d["object"], &d["hand"], &d["preshape"]),
        (&"cup".into(), &"sah".into(), &"open".into())
    );
    assert_eq!(file_states(&store), before, "list wrote to the store");
}
