//! `graspdb list --json` and `graspdb merge` against stores written through the store API.

use crate::common::cli::{ok, run};
use crate::common::realbuild::object_names;
use graspdb_test_records as test_records;

use graspdb_schema::store_records::GraspSet;
use graspdb_schema::*;
use graspdb_store::StoreWriter;
use std::path::Path;

fn hand() -> HandModel {
    test_records::palm_hand("sah", &["paper_closed", "paper_open"])
}

fn grasp(stable: bool) -> Grasp {
    let epsilon = if stable { 0.02 } else { 0.0 };
    test_records::grasp("paper_open", stable, epsilon, 0.1)
}

/// A store with one object `name` (scale `scale`) holding `n` grasps, the first `s` stable.
fn write_store(dir: &Path, objects: &[(&str, f64, usize, usize)]) {
    let w = StoreWriter::begin(dir).unwrap();
    w.put_hand(&hand()).unwrap();
    for &(name, scale, n, s) in objects {
        let rec = ObjectRecord {
            file: format!("{name}.off"),
            object_scale: scale,
            vertex_count: 3,
            face_count: 1,
            area: 0.5,
            closed: false,
            input_hash: 2,
            ..test_records::object_record(name)
        };
        w.put_object(&rec, &StoredMesh::default(), &[]).unwrap();
        let grasps = (0..n).map(|i| grasp(i < s)).collect();
        let set = GraspSet {
            input_hash: 3,
            ..test_records::grasp_set(name, "sah", "paper_open", grasps)
        };
        w.put_results(&set, &[]).unwrap();
    }
    w.commit(&BuildMetadata {
        units_built: 1,
        failed: vec![FailedInput {
            file: "broken.stl".into(),
            reason: "truncated".into(),
        }],
        ..test_records::metadata(&[("sah", &["paper_open"])])
    })
    .unwrap();
}

#[test]
fn list_json_has_the_design_fields() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("s");
    write_store(&store, &[("mug", 0.5, 3, 2)]);
    let out = run(&["list", "--store", store.to_str().unwrap(), "--json"]);
    ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["generation"], 1);
    assert_eq!(v["hands"][0]["name"], "sah");
    assert_eq!(
        v["hands"][0]["preshapes"],
        serde_json::json!(["paper_closed", "paper_open"])
    );
    assert_eq!(v["objects"][0]["name"], "mug");
    assert_eq!(v["objects"][0]["object_scale"], 0.5);
    assert_eq!(v["objects"][0]["grasps"], 3);
    assert_eq!(v["objects"][0]["stable"], 2);
    assert_eq!(v["failed"][0]["file"], "broken.stl");
    assert_eq!(v["failed"][0]["reason"], "truncated");
    assert_eq!(v["parameters"]["sampling"]["samples"], 1000);
}

#[test]
fn missing_store_fails_naming_the_path() {
    let t = tempfile::tempdir().unwrap();
    let missing = t.path().join("nowhere");
    let out = run(&["list", "--store", missing.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains(missing.to_str().unwrap()));
}

#[test]
fn merge_cli_unions_shards() {
    let t = tempfile::tempdir().unwrap();
    let (a, b, m) = (t.path().join("a"), t.path().join("b"), t.path().join("m"));
    write_store(&a, &[("mug", 1.0, 2, 1)]);
    write_store(&b, &[("box", 1.0, 4, 4)]);
    let out = run(&[
        "merge",
        "--into",
        m.to_str().unwrap(),
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    ok(&out);
    let out = run(&["list", "--store", m.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(object_names(&v), vec!["box", "mug"]);
    assert_eq!(v["failed"].as_array().unwrap().len(), 1, "deduplicated");
    // The same object in two shards with different content is refused.
    write_store(&b, &[("mug", 2.0, 1, 1)]);
    let out = run(&[
        "merge",
        "--into",
        t.path().join("m2").to_str().unwrap(),
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("mug"));
}
