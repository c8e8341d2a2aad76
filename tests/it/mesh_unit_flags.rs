//! `--unit mm|cm|m|in` is one flag with one rule on every command that reads a mesh file
//! (`plan`, `match`, `inspect`, `export --mesh`, `render --mesh`; `build` has its own tests):
//! a sphere of radius 40 written in millimetres is refused by each without the flag, naming
//! the file and suggesting `--unit mm`, before anything sized by the object is allocated; with
//! `--unit mm` it is read as 40 mm (`object_scale` 0.001, coordinates in metres); and
//! `--longest-side` wins over `--unit`.

use crate::common::cli::{json, ok, run, write_off};
use graspdb_fixtures::analytic_meshes::icosphere;
use std::path::{Path, PathBuf};

/// An icosphere of radius 40 (mm) as an OFF file, and its longest bounding-box side (mm).
fn millimetre_sphere(dir: &Path) -> (PathBuf, f64) {
    let m = icosphere(40.0, 400);
    let (lo, hi) = m.bounding_box().unwrap();
    let longest = (hi - lo).max();
    let path = dir.join("ball_mm.off");
    write_off(&path, &m);
    (path, longest)
}

#[test]
fn every_mesh_command_refuses_millimetres_read_as_metres_and_suggests_unit_mm() {
    let dir = tempfile::tempdir().unwrap();
    let (mesh, _) = millimetre_sphere(dir.path());
    let m = mesh.to_str().unwrap();
    let out_glb = dir.path().join("x.glb");
    let out_png = dir.path().join("x.png");
    let cases: Vec<Vec<&str>> = vec![
        vec!["plan", "--mesh", m, "--preshape", "cylindrical", "--json"],
        vec!["match", "--mesh", m, "--preshape", "cylindrical", "--json"],
        vec!["inspect", "--mesh", m, "--vertex", "0", "--json"],
        vec![
            "export",
            "--mesh",
            m,
            "--mesh-only",
            "--out",
            out_glb.to_str().unwrap(),
        ],
        vec![
            "render",
            "--mesh",
            m,
            "--mesh-only",
            "--out",
            out_png.to_str().unwrap(),
        ],
    ];
    for args in &cases {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("ball_mm.off") && err.contains("--unit mm"),
            "{args:?}: {err}"
        );
        // One message, the file named once.
        assert_eq!(err.matches("ball_mm.off").count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn unit_mm_reads_millimetres_and_longest_side_wins() {
    let dir = tempfile::tempdir().unwrap();
    let (mesh, longest) = millimetre_sphere(dir.path());
    let m = mesh.to_str().unwrap();
    let v = json(&run(&[
        "inspect", "--mesh", m, "--vertex", "0", "--unit", "mm", "--json",
    ]));
    assert_eq!(v["object_scale"], 0.001);
    let p: Vec<f64> = v["position"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let r = p.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        (r - 0.040).abs() < 1e-9,
        "vertex 0 at {r} m, not on the 40 mm sphere"
    );

    let v = json(&run(&[
        "match",
        "--mesh",
        m,
        "--unit",
        "mm",
        "--preshape",
        "cylindrical",
        "--json",
    ]));
    assert_eq!(v["object_scale"], 0.001);

    // --longest-side 0.1: the sphere becomes 0.1 m across whatever the unit.
    let v = json(&run(&[
        "inspect",
        "--mesh",
        m,
        "--vertex",
        "0",
        "--unit",
        "in",
        "--longest-side",
        "0.1",
        "--json",
    ]));
    let s = v["object_scale"].as_f64().unwrap();
    assert!((s - 0.1 / longest).abs() < 1e-9 * s, "object_scale {s}");

    let glb = dir.path().join("ball.glb");
    let out = run(&[
        "export",
        "--mesh",
        m,
        "--unit",
        "mm",
        "--mesh-only",
        "--out",
        glb.to_str().unwrap(),
    ]);
    ok(&out);
    assert!(std::fs::metadata(&glb).unwrap().len() > 0);

    // An unknown unit is a usage error naming the units.
    let out = run(&["inspect", "--mesh", m, "--vertex", "0", "--unit", "ft"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("mm, cm, m, in"));
}
