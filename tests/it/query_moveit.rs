//! `graspdb query --format moveit` validates against `docs/moveit_grasp.schema.json` (field
//! names of `moveit_msgs/Grasp`) and carries the same grasps as `--format json`.
//!
//! The validator is a small hand-written one for the keywords the schema uses (`type`,
//! `required`, `properties`, `additionalProperties: false`, `items`, `minItems`, `$ref` to
//! `#/$defs/...`): the `jsonschema` crate would add dozens of crates to a shared 2-core build
//! for these few keywords. It refuses any other keyword, so the schema cannot silently use one
//! it does not check.

use serde_json::Value;
use std::process::Command;

use crate::common::cli::json;
use crate::common::served_store;

use served_store::{write_store, BIN};

fn validate(root: &Value, schema: &Value, v: &Value, path: &str) -> Result<(), String> {
    let s = schema
        .as_object()
        .ok_or(format!("{path}: schema not an object"))?;
    if let Some(r) = s.get("$ref") {
        let name = r.as_str().unwrap().trim_start_matches("#/$defs/");
        return validate(root, &root["$defs"][name], v, path);
    }
    for k in s.keys() {
        let known = [
            "type",
            "required",
            "properties",
            "additionalProperties",
            "items",
            "minItems",
            "$schema",
            "$id",
            "$defs",
            "title",
            "description",
        ];
        if !known.contains(&k.as_str()) {
            return Err(format!("{path}: the validator does not check `{k}`"));
        }
    }
    if let Some(t) = s.get("type").and_then(Value::as_str) {
        let ok = match t {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "number" => v.is_number(),
            _ => return Err(format!("{path}: type {t}")),
        };
        if !ok {
            return Err(format!("{path}: not a {t}: {v}"));
        }
    }
    if let Some(obj) = v.as_object() {
        for r in s
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let r = r.as_str().unwrap();
            if !obj.contains_key(r) {
                return Err(format!("{path}: missing `{r}`"));
            }
        }
        let props = s.get("properties").and_then(Value::as_object);
        for (k, val) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(ps) => validate(root, ps, val, &format!("{path}.{k}"))?,
                None if s.get("additionalProperties") == Some(&Value::Bool(false)) => {
                    return Err(format!("{path}: unexpected `{k}`"))
                }
                None => {}
            }
        }
    }
    if let Some(arr) = v.as_array() {
        if let Some(min) = s.get("minItems").and_then(Value::as_u64) {
            if (arr.len() as u64) < min {
                return Err(format!("{path}: fewer than {min} items"));
            }
        }
        if let Some(items) = s.get("items") {
            for (i, x) in arr.iter().enumerate() {
                validate(root, items, x, &format!("{path}[{i}]"))?;
            }
        }
    }
    Ok(())
}

#[test]
fn moveit_output_validates_against_the_schema_and_matches_the_json() {
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/docs/moveit_grasp.schema.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let tmp = tempfile::tempdir().unwrap();
    write_store(tmp.path(), 2, 0.0);
    let pose = "0.3,-0.2,0.5,0,0,0.3826834,0.9238795";
    let run = |format: &str, extra: &[&str]| -> Value {
        json(
            &Command::new(BIN)
                .args(["query", "--store"])
                .arg(tmp.path())
                .args(["--object", "thing1", "-k", "6", "--format", format])
                .args(extra)
                .output()
                .unwrap(),
        )
    };
    for extra in [&[][..], &["--object-pose", pose][..]] {
        let m = run("moveit", extra);
        validate(&schema, &schema, &m, "$").unwrap();
        let j = run("json", extra);
        let (ms, js) = (m.as_array().unwrap(), j["grasps"].as_array().unwrap());
        assert_eq!(ms.len(), js.len());
        assert!(!ms.is_empty());
        let hand = served_store::hand();
        let names: Vec<&str> = hand.joints.iter().map(|x| x.name.as_str()).collect();
        for (m, g) in ms.iter().zip(js) {
            // The id names the store generation the grasp id belongs to.
            assert_eq!(
                m["id"],
                format!(
                    "thing1/duo/{}@{}:{}",
                    g["grasp_id"].as_u64().unwrap(),
                    j["store_id"].as_str().unwrap(),
                    j["generation"].as_u64().unwrap()
                )
            );
            assert_eq!(m["grasp_pose"]["header"]["frame_id"], j["frame_id"]);
            let p = &m["grasp_pose"]["pose"];
            let t = &g["pose"]["translation"];
            let q = &g["pose"]["rotation"];
            assert_eq!(
                [
                    &p["position"]["x"],
                    &p["position"]["y"],
                    &p["position"]["z"]
                ],
                [&t[0], &t[1], &t[2]]
            );
            assert_eq!(
                [
                    &p["orientation"]["x"],
                    &p["orientation"]["y"],
                    &p["orientation"]["z"],
                    &p["orientation"]["w"]
                ],
                [&q[0], &q[1], &q[2], &q[3]]
            );
            assert_eq!(m["grasp_quality"], g["epsilon"]);
            let jt = &m["grasp_posture"];
            assert_eq!(jt["joint_names"], serde_json::json!(names));
            for (i, n) in names.iter().enumerate() {
                assert_eq!(jt["points"][0]["positions"][i], g["joints"][*n]);
            }
            let d = &m["pre_grasp_approach"]["direction"]["vector"];
            let a = &g["approach"];
            assert_eq!([&d["x"], &d["y"], &d["z"]], [&a[0], &a[1], &a[2]]);
            let pre = m["pre_grasp_posture"]["points"][0]["positions"]
                .as_array()
                .unwrap();
            assert_eq!(pre.len(), names.len());
        }
    }
    // The schema refuses what moveit_msgs/Grasp does not have.
    let mut bad = run("moveit", &[]);
    bad[0]["grasp_pose"]["pose"]["rotation"] = serde_json::json!([0, 0, 0, 1]);
    assert!(validate(&schema, &schema, &bad, "$").is_err());
}
