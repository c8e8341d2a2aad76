//! `graspdb quality` end to end: the analytic cases through the command line.

use crate::common::cli::{graspdb, json};

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const POLES: &str = r#"[
 {"point": [1,0,0], "normal": [1,0,0]}, {"point": [-1,0,0], "normal": [-1,0,0]},
 {"point": [0,1,0], "normal": [0,1,0]}, {"point": [0,-1,0], "normal": [0,-1,0]},
 {"point": [0,0,1], "normal": [0,0,1]}, {"point": [0,0,-1], "normal": [0,0,-1]}]"#;

#[test]
fn six_poles_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(&dir, "poles.json", POLES);
    // Defaults: centre = centroid of the contacts (the origin), scale = 1 (largest distance).
    let v = json(
        &graspdb()
            .args(["quality", "--json", "--contacts"])
            .arg(&f)
            .output()
            .unwrap(),
    );
    assert!(
        (v["epsilon"].as_f64().unwrap() - 0.4082).abs() < 1e-3,
        "{v}"
    );
    assert_eq!(v["stable"], true);
    assert_eq!(v["contacts"], 6);
    assert_eq!(v["edges"], 8);
    assert_eq!(v["mu"], 0.5);
    assert_eq!(v["torque_scale"], 1.0);
    assert_eq!(v["centre"], serde_json::json!([0.0, 0.0, 0.0]));
}

#[test]
fn antipodal_pair_is_not_stable_and_flags_are_honoured() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        &dir,
        "pair.json",
        r#"[{"point": [1,0,0], "normal": [1,0,0]}, {"point": [-1,0,0], "normal": [-1,0,0]}]"#,
    );
    let v = json(
        &graspdb()
            .args(["quality", "--json", "--mu", "0.3", "--edges", "6"])
            .args(["--torque-scale", "2", "--centre", "0,-1,0.5", "--contacts"])
            .arg(&f)
            .output()
            .unwrap(),
    );
    assert_eq!(v["epsilon"], 0.0);
    assert_eq!(v["stable"], false);
    assert_eq!(v["edges"], 6);
    assert_eq!(v["torque_scale"], 2.0);
    assert_eq!(v["centre"], serde_json::json!([0.0, -1.0, 0.5]));
}

#[test]
fn broken_contact_files_give_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text, needle) in [
        ("garbage.json", "not json", "expected a JSON array"),
        ("empty.json", "[]", "no contacts"),
        (
            "zero.json",
            r#"[{"point": [0,0,0], "normal": [0,0,0]}, {"point": [1,0,0], "normal": [1,0,0]}]"#,
            "contact 0",
        ),
    ] {
        let f = write(&dir, name, text);
        let out = graspdb()
            .args(["quality", "--contacts"])
            .arg(&f)
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle) && err.contains(name), "{name}: {err}");
    }
}

/// L∞ through the CLI: duplicating every contact doubles ε∞ exactly (CH(A ⊕ A) = 2·CH(A)),
/// while the L1 ε is unchanged; the JSON names the metric.
#[test]
fn linf_metric_doubles_with_duplicated_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let s = 1.0 / 3f64.sqrt();
    let tetra: Vec<serde_json::Value> = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ]
    .iter()
    .map(|v: &[f64; 3]| {
        let n = [v[0] * s, v[1] * s, v[2] * s];
        serde_json::json!({"point": n, "normal": n})
    })
    .collect();
    let twice: Vec<_> = tetra.iter().chain(tetra.iter()).cloned().collect();
    let once_f = write(&dir, "once.json", &serde_json::to_string(&tetra).unwrap());
    let twice_f = write(&dir, "twice.json", &serde_json::to_string(&twice).unwrap());
    let eps = |f: &std::path::Path, metric: &str| {
        let v = json(
            &graspdb()
                .args(["quality", "--json", "--edges", "3", "--torque-scale", "1"])
                .args(["--centre", "0,0,0", "--metric", metric, "--contacts"])
                .arg(f)
                .output()
                .unwrap(),
        );
        assert_eq!(v["metric"], metric);
        v["epsilon"].as_f64().unwrap()
    };
    let (a, b) = (eps(&once_f, "linf"), eps(&twice_f, "linf"));
    assert!(a > 0.0);
    assert!((b - 2.0 * a).abs() < 1e-6 * a, "{a} → {b}");
    let (c, d) = (eps(&once_f, "l1"), eps(&twice_f, "l1"));
    assert!(c > 0.0 && (c - d).abs() < 1e-9, "{c} vs {d}");
}

#[test]
fn too_many_contacts_are_refused_for_both_metrics_before_any_hull() {
    // 2000 contacts once ran for over 90 s (L1); now both metrics refuse them at once.
    let dir = tempfile::tempdir().unwrap();
    let contacts: Vec<String> = (0..2000)
        .map(|i| {
            let a = i as f64 * 0.61;
            let (x, y, z) = (a.cos(), a.sin(), ((i % 7) as f64 - 3.0) / 3.0);
            format!(r#"{{"point": [{x}, {y}, {z}], "normal": [{x}, {y}, 0]}}"#)
        })
        .collect();
    let f = write(&dir, "many.json", &format!("[{}]", contacts.join(",")));
    for metric in ["l1", "linf"] {
        let out = graspdb()
            .args(["quality", "--metric", metric, "--contacts"])
            .arg(&f)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{metric}: {err}");
        assert!(
            err.contains("many.json") && err.contains("2000 contacts") && err.contains("64"),
            "{metric}: {err}"
        );
    }
}
