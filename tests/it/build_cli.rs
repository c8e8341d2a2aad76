//! `graspdb build` end to end with the real binary: the built-in default hand works from any
//! working directory, a flipped byte in a built store's record is detected, reported and never
//! served (and the next build repairs it), and a no-change rebuild reports its skipped units.

use crate::common::realbuild;
use realbuild::*;
use std::process::Command;

/// Regression: the default hand was the relative path `data/hands/sah.toml`, so `graspdb build`
/// without `--hand` failed when run from any directory but the repository root.
#[test]
fn default_hand_is_built_in_and_works_from_another_cwd() {
    let t = tempfile::tempdir().unwrap();
    let objects = t.path().join("objects");
    std::fs::create_dir_all(&objects).unwrap();
    std::fs::copy(
        repo_file("data/objects/demo_bottle.off"),
        objects.join("demo_bottle.off"),
    )
    .unwrap();
    let cwd = t.path().join("elsewhere");
    std::fs::create_dir_all(&cwd).unwrap();
    assert!(!cwd.join("data/hands/sah.toml").exists());
    let out = Command::new(env!("CARGO_BIN_EXE_graspdb"))
        .current_dir(&cwd)
        .args([
            "build",
            "--store",
            "store",
            "--objects",
            objects.to_str().unwrap(),
            "--preshape",
            PRESHAPE,
            "--samples",
            SAMPLES,
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let list = list_json(&cwd.join("store"));
    assert_eq!(list["hands"][0]["name"], "sah");
    // The whole SAH hand file: all four preshapes, as in data/hands/sah.toml.
    assert_eq!(
        list["hands"][0]["preshapes"],
        serde_json::json!(["paper_closed", "paper_open", "cylindrical", "wide_open"])
    );
    assert_eq!(object_names(&list), ["demo_bottle"]);
    let help = run(&["build", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("built into this binary"));
}

/// Regression: the rebuild summary said "0 skipped" when nothing had changed.
#[test]
fn no_change_rebuild_summary_says_units_skipped_not_0() {
    let t = tempfile::tempdir().unwrap();
    let (objects, names) = demo_objects_in(t.path());
    let store = t.path().join("store");
    assert!(build(&store, &objects, &[]).status.success());
    let first = list_json(&store);
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary = String::from_utf8_lossy(&out.stdout);
    // One preshape per object, all current.
    let want = format!(
        "{n} objects ({n} unchanged), 0 units built, {n} skipped",
        n = names.len()
    );
    assert!(summary.contains(&want), "{summary}");
    let list = list_json(&store);
    assert_eq!(list["build"]["units_skipped"], names.len());
    assert_eq!(list["build"]["units_built"], 0);
    // Each object's timings are those of the build that made it: every stage that ran took
    // time, every candidate is counted, and a rebuild that skipped everything keeps them.
    for (o, again) in first["objects"]
        .as_array()
        .unwrap()
        .iter()
        .zip(list["objects"].as_array().unwrap())
    {
        let t = &o["timings"];
        for stage in ["load", "descriptors", "matching"] {
            assert!(
                t[stage].as_f64().unwrap() > 0.0,
                "{}: {stage} in {t}",
                o["name"]
            );
        }
        // The final stage is timed even when matching leaves it no candidate.
        let candidates = t["candidates"].as_u64().unwrap();
        let final_seconds = t["final_configuration"].as_f64().unwrap();
        assert!(candidates == 0 || final_seconds > 0.0, "{}: {t}", o["name"]);
        assert_eq!(again["timings"], *t, "{}", o["name"]);
    }
    let candidates: u64 = first["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["timings"]["candidates"].as_u64().unwrap())
        .sum();
    assert!(
        candidates > 0,
        "no candidate reached the final configuration"
    );
}

/// One byte of a stored grasp record flipped on disk: `query` and `list` report the damaged
/// tree and key and serve nothing from it, while the other objects are still served (a regression
/// test: one damaged record used to make `query` refuse every object), and the next build drops the damaged record and rebuilds it to the original.
#[test]
fn flipped_byte_in_built_store_is_detected_reported_and_rebuilt() {
    let t = tempfile::tempdir().unwrap();
    let (objects, store) = built_demo_store(t.path());
    let before = query_content(&store, "demo_bottle");
    let g = graspdb_store::Store::current_generation_id(&store)
        .unwrap()
        .unwrap();
    {
        let path = graspdb_store::gen_file::file_path(&store, g);
        let f = graspdb_store::gen_file::GenFile::read(&path).unwrap();
        let key = graspdb_store::keys::object_hand_preshape("demo_bottle", "sah", PRESHAPE);
        let span = f.record_span("grasps", &key).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[span.start + span.len() / 2] ^= 0x04;
        std::fs::write(&path, bytes).unwrap();
    }
    let s = store.to_str().unwrap();
    let q = run(&["query", "--store", s, "--object", "demo_bottle", "--json"]);
    assert!(!q.status.success(), "damaged record served");
    assert!(q.stdout.is_empty(), "nothing printed from a damaged record");
    let e = stderr(&q);
    assert!(e.contains("grasps") && e.contains("demo_bottle"), "{e}");
    assert!(e.to_lowercase().contains("checksum"), "{e}");
    // list names the damaged record and lists the rest (it used to print nothing).
    let l = run(&["list", "--store", s, "--json"]);
    assert_eq!(l.status.code(), Some(1), "{}", stderr(&l));
    assert!(stderr(&l).contains("demo_bottle"), "{}", stderr(&l));
    let listed: serde_json::Value = serde_json::from_slice(&l.stdout).unwrap();
    assert_eq!(listed["objects"].as_array().unwrap().len(), 3);
    assert_eq!(listed["damaged_grasp_sets"][0]["object"], "demo_bottle");
    // The other objects are still served, with a warning naming the damaged record.
    let q = run(&["query", "--store", s, "--object", "demo_box", "--json"]);
    assert!(q.status.success(), "{}", stderr(&q));
    assert!(stderr(&q).contains("demo_bottle"), "{}", stderr(&q));
    serde_json::from_slice::<serde_json::Value>(&q.stdout).unwrap();
    let reader = graspdb_store::Store::open(&store).unwrap();
    assert!(reader.grasps("demo_bottle", "sah").is_err());
    reader.grasps("demo_box", "sah").unwrap();
    // The next build drops the damaged object (no intact generation holds it) and rebuilds
    // only its unit.
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("1 units built, 2 skipped"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(query_content(&store, "demo_bottle"), before);
}

/// `--checkpoint-every 1` commits a generation after each changed object but the last, and the
/// result equals a build without checkpoints.
#[test]
fn checkpoint_every_flag_commits_per_object_and_equals_a_plain_build() {
    let t = tempfile::tempdir().unwrap();
    let (objects, names) = demo_objects_in(t.path());
    let (plain, ck) = (t.path().join("plain"), t.path().join("ck"));
    assert!(build(&plain, &objects, &[]).status.success());
    let out = build(&ck, &objects, &["--checkpoint-every", "1", "--keep", "10"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let list = list_json(&ck);
    assert_eq!(list["generation"], names.len(), "one generation per object");
    assert_eq!(snapshot(&ck), snapshot(&plain));
}
