//! JSON equality up to the f32 rounding of the shared-memory reply, for comparing
//! `query --via-service --json` with the direct `query --json`, and a child process that is
//! killed when dropped (the servers those tests start).

use serde_json::Value;
use std::process::Child;

/// Asserts `a` and `b` have the same structure and keys, equal strings and booleans, and
/// numbers within 1e-5 relative (f32 through shared memory is ~6e-8, plus the world transform
/// in f32). `path` names the place in failure messages.
pub fn assert_close(a: &Value, b: &Value, path: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-5 * (1.0 + x.abs()),
                "{path}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                assert_close(p, q, &format!("{path}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| m.keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(x), keys(y), "{path}: keys");
            for (k, v) in x {
                assert_close(v, &y[k], &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

/// The keys of a grasp in every JSON that prints grasps (`plan`, `query`, the wire clients).
pub const GRASP_KEYS: [&str; 7] = [
    "rank",
    "preshape",
    "pose",
    "joints",
    "dissimilarity",
    "epsilon",
    "stable",
];

/// A child process killed (SIGKILL) and reaped when dropped.
pub struct Proc(pub Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Every key a wire client (Python, C, C++) prints equals the direct `graspdb query --json`'s (numbers within f32
/// rounding); both print the same number of grasps.
pub fn assert_wire_fields(direct: &Value, py: &Value, what: &str) {
    let (d, p) = (direct.as_object().unwrap(), py.as_object().unwrap());
    for (k, v) in p {
        if k == "grasps" {
            continue;
        }
        let dv = d
            .get(k)
            .unwrap_or_else(|| panic!("{what}: direct JSON lacks `{k}`"));
        assert_close(dv, v, &format!("{what}.{k}"));
    }
    let (dg, pg) = (
        direct["grasps"].as_array().unwrap(),
        py["grasps"].as_array().unwrap(),
    );
    assert_eq!(dg.len(), pg.len(), "{what}: number of grasps");
    for (i, (a, b)) in dg.iter().zip(pg).enumerate() {
        for (k, v) in b.as_object().unwrap() {
            let av = a
                .get(k)
                .unwrap_or_else(|| panic!("{what}: direct grasp lacks `{k}`"));
            assert_close(av, v, &format!("{what}.grasps[{i}].{k}"));
        }
    }
    // The reply's provenance is there and is the store's (a null on both sides would pass the
    // comparison above without proving anything).
    for k in ["generation", "store_id"] {
        let v = p
            .get(k)
            .unwrap_or_else(|| panic!("{what}: client JSON lacks `{k}`"));
        assert!(!v.is_null(), "{what}: client JSON has a null `{k}`");
    }
    // The fields the wire carries are all there.
    for k in GRASP_KEYS.iter().chain(&["grasp_id", "approach"]) {
        for g in pg {
            assert!(g.get(k).is_some(), "{what}: client grasp lacks `{k}`");
        }
    }
}
