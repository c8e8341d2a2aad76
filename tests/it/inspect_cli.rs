//! `graspdb inspect` end to end, on the real binary: the JSON of design.md checked against a
//! sphere's analytic truth, the `--distances` file against great-circle distances, clear errors
//! for bad input, and every shared mesh.

use crate::common::cli::{json, run, write_off};
use graspdb_fixtures::analytic_meshes::{great_circle_distance, icosphere};
use graspdb_fixtures::shared_data::shared_data_dir;
use nalgebra::Point3;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const SPHERE_R: f64 = 0.05;
const PATCH_R: f64 = 0.03;

/// An icosphere of radius 50 mm (10 242 vertices) as an OFF file.
fn sphere_off(dir: &Path) -> PathBuf {
    let path = dir.join("sphere.off");
    write_off(&path, &icosphere(SPHERE_R, 10_242));
    path
}

fn point(v: &Value) -> Point3<f64> {
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), 3, "{v}");
    Point3::new(
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    )
}

fn keys(v: &Value) -> BTreeSet<&str> {
    v.as_object().unwrap().keys().map(String::as_str).collect()
}

/// design.md's `inspect --json` keys, plus `object_scale` (design.md: "reported as
/// `object_scale` in every JSON output").
const TOP_KEYS: [&str; 10] = [
    "vertex",
    "position",
    "normal",
    "kappa_min",
    "kappa_max",
    "shape_index",
    "curvedness",
    "symmetry_distance",
    "circles",
    "object_scale",
];
/// design.md's circle keys, plus the documented `complete` flag (docs/design/geodesic.md §3).
const CIRCLE_KEYS: [&str; 4] = ["radius", "points", "normals", "complete"];

/// Runs `graspdb inspect --mesh MESH --vertex VERTEX EXTRA…` to the end.
fn inspect(mesh: &Path, vertex: &str, extra: &[&str]) -> std::process::Output {
    let args = [
        "inspect",
        "--mesh",
        mesh.to_str().unwrap(),
        "--vertex",
        vertex,
    ];
    run(&[&args[..], extra].concat())
}

#[test]
fn inspect_json_on_a_sphere_matches_analytic_truth() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = sphere_off(dir.path());
    let json = json(&inspect(&mesh, "17", &["--json"]));
    assert_eq!(keys(&json), TOP_KEYS.into_iter().collect());
    assert_eq!(json["vertex"], 17);
    assert_eq!(json["object_scale"].as_f64().unwrap(), 1.0);

    let centre = point(&json["position"]);
    assert!((centre.coords.norm() - SPHERE_R).abs() < 1e-9, "{centre}");
    let normal = point(&json["normal"]).coords;
    assert!((normal.norm() - 1.0).abs() < 1e-9);
    // The vertex normal of a fine icosphere is radial.
    assert!(normal.dot(&centre.coords.normalize()) > 0.999);

    let si = json["shape_index"].as_f64().unwrap();
    assert!((si - 1.0).abs() <= 0.05, "shape index {si}");
    let (kmin, kmax) = (
        json["kappa_min"].as_f64().unwrap(),
        json["kappa_max"].as_f64().unwrap(),
    );
    assert!(kmin <= kmax);
    for k in [kmin, kmax] {
        // 1/r = 20 m⁻¹; the fit over ±0.6 rad arcs is known to be biased by ~10%.
        assert!((k - 1.0 / SPHERE_R).abs() <= 0.15 / SPHERE_R, "κ {k}");
    }
    // Curvedness sqrt((κmin² + κmax²)/2) = 1/r on a sphere, to the same tolerance.
    let c = json["curvedness"].as_f64().unwrap();
    assert!(
        (c - 1.0 / SPHERE_R).abs() <= 0.15 / SPHERE_R,
        "curvedness {c}"
    );
    let sd = json["symmetry_distance"].as_f64().unwrap();
    assert!(sd >= 0.0);
    // Per point and reflection, far below the 1.5 mm circle spacing on a symmetric patch.
    assert!(sd / (2.0 * 8.0 * 50.0) < 2e-4, "Sd {sd}");

    let circles = json["circles"].as_array().unwrap();
    assert_eq!(circles.len(), 8);
    for (m, circle) in circles.iter().enumerate() {
        assert_eq!(keys(circle), CIRCLE_KEYS.into_iter().collect());
        let r = circle["radius"].as_f64().unwrap();
        let expected = PATCH_R * (m + 1) as f64 / 8.0;
        assert!((r - expected).abs() < 1e-12, "circle {m}: radius {r}");
        assert_eq!(circle["complete"], true, "circle {m}");
        let points = circle["points"].as_array().unwrap();
        let normals = circle["normals"].as_array().unwrap();
        assert_eq!(points.len(), 50);
        assert_eq!(normals.len(), 50);
        for (p, n) in points.iter().zip(normals) {
            let (p, n) = (point(p), point(n).coords);
            // On the sphere (chords of the mesh sag by < 0.1 mm), at geodesic distance r.
            assert!((p.coords.norm() - SPHERE_R).abs() < 2e-4);
            let gc = great_circle_distance(SPHERE_R, &centre, &p);
            assert!((gc - r).abs() <= 0.01 * r + 1e-4, "circle {m}: {gc} vs {r}");
            assert!((n.norm() - 1.0).abs() < 1e-9);
            assert!(n.dot(&p.coords.normalize()) > 0.999);
        }
    }
}

#[test]
fn inspect_distances_file_gives_great_circle_distances_and_inf_beyond_the_radius() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = sphere_off(dir.path());
    let file = dir.path().join("d.txt");
    let json = json(&inspect(
        &mesh,
        "100",
        &["--json", "--distances", file.to_str().unwrap()],
    ));
    let centre = point(&json["position"]);
    let text = std::fs::read_to_string(&file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 10_242, "one line per vertex");
    let (mut finite, mut sum_rel, mut infinite) = (0usize, 0.0, 0usize);
    for line in lines {
        let f: Vec<&str> = line.split(' ').collect();
        assert_eq!(f.len(), 4, "`x y z d`: {line}");
        let p = Point3::new(
            f[0].parse::<f64>().unwrap(),
            f[1].parse::<f64>().unwrap(),
            f[2].parse::<f64>().unwrap(),
        );
        assert!((p.coords.norm() - SPHERE_R).abs() < 1e-9, "{line}");
        let gc = great_circle_distance(SPHERE_R, &centre, &p);
        if f[3] == "inf" {
            infinite += 1;
            assert!(gc > 0.98 * PATCH_R, "inf at great-circle distance {gc}");
        } else {
            let d: f64 = f[3].parse().unwrap();
            assert!((0.0..=PATCH_R).contains(&d), "{line}");
            assert!(
                gc < 1.02 * PATCH_R,
                "finite d {d} at great-circle distance {gc}"
            );
            if gc > 1e-9 {
                sum_rel += (d - gc).abs() / gc;
                assert!((d - gc).abs() <= 0.03 * gc + 2e-4, "{d} vs {gc}");
            } else {
                assert_eq!(d, 0.0);
            }
            finite += 1;
        }
    }
    // The cap of geodesic radius R holds 2πr²(1 − cos(R/r)) / (4πr²) of the sphere's vertices.
    let cap = (1.0 - (PATCH_R / SPHERE_R).cos()) / 2.0;
    let expected = cap * 10_242.0;
    assert!(
        (finite as f64 - expected).abs() < 0.05 * expected,
        "{finite} finite, expected ~{expected:.0}"
    );
    assert!(infinite > 0);
    let mean_rel = sum_rel / (finite - 1) as f64;
    assert!(mean_rel < 0.01, "mean relative error {mean_rel}");
}

#[test]
fn inspect_rejects_a_vertex_out_of_range_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = sphere_off(dir.path());
    let out = inspect(&mesh, "10242", &["--json"]);
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sphere.off"), "{err}");
    assert!(err.contains("10242"), "{err}");
    assert!(err.contains("out of range"), "{err}");
    // Regression: "vertex 10242: vertex 10242 is out of range".
    assert_eq!(err.matches("vertex 10242").count(), 1, "said once: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn inspect_rejects_a_broken_mesh_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    for (name, body) in [
        ("truncated.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n"),
        ("index.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
        ("empty.obj", ""),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, body).unwrap();
        let out = run(&["inspect", "--mesh", path.to_str().unwrap(), "--vertex", "0"]);
        assert!(!out.status.success(), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(name), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}

#[test]
fn inspect_works_on_every_shared_mesh() {
    let Some(dir) = shared_data_dir() else {
        eprintln!("skipped: the shared data directory is absent");
        return;
    };
    let meshes = dir.join("meshes");
    let Ok(entries) = std::fs::read_dir(&meshes) else {
        eprintln!("skipped: {} is absent", meshes.display());
        return;
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("obj" | "off" | "ply" | "stl")
            )
        })
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no meshes in {}", meshes.display());
    for file in files {
        let out = inspect(&file, "0", &["--longest-side", "0.3", "--json"]);
        let name = file.display();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let json: Value = serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("{name}: invalid JSON: {e}"));
        assert_eq!(keys(&json), TOP_KEYS.into_iter().collect(), "{name}");
        let si = json["shape_index"].as_f64().unwrap();
        assert!((-1.0..=1.0).contains(&si), "{name}: Si {si}");
        assert!(json["object_scale"].as_f64().unwrap() > 0.0, "{name}");
        for key in ["kappa_min", "kappa_max", "curvedness", "symmetry_distance"] {
            assert!(json[key].as_f64().unwrap().is_finite(), "{name}: {key}");
        }
        let circles = json["circles"].as_array().unwrap();
        assert_eq!(circles.len(), 8, "{name}");
        for c in circles {
            assert_eq!(keys(c), CIRCLE_KEYS.into_iter().collect(), "{name}");
            assert_eq!(c["points"].as_array().unwrap().len(), 50, "{name}");
        }
    }
}
