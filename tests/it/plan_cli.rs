//! `graspdb plan` end to end with the real binary: the demo mug gets stable grasps that pass an
//! independent penetration check (tests/common/penetration.rs) and whose ε, recomputed by
//! `graspdb quality` from the printed contacts, is above the stability floor; an oversized
//! sphere gets none, with the reason printed and exit status 0; a broken mesh is an error that
//! names the file.

use crate::common::cli::{assert_truncated_mesh_refused, graspdb, json, ok, write_off};
use crate::common::grasp_checks;
use crate::common::json_close::GRASP_KEYS;
use crate::common::penetration;

use graspdb_builder::mesh::SurfaceMesh;
use std::path::{Path, PathBuf};

fn sah() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/data/hands/sah.toml"))
}

/// Runs `plan --json` with few samples and candidates (fast in the test profile).
fn plan_json(mesh: &Path, preshape: &str) -> serde_json::Value {
    let out = graspdb()
        .args(["plan", "--json", "-k", "50", "--samples", "150"])
        .args(["--candidates", "12", "--preshape", preshape, "--hand"])
        .arg(sah())
        .arg("--mesh")
        .arg(mesh)
        .output()
        .unwrap();
    ok(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Volume centroid (tetrahedra origin–face) and largest vertex distance from it: the
/// pipeline's torque centre and scale, computed here from the mesh alone.
fn centroid_and_radius(m: &SurfaceMesh) -> ([f64; 3], f64) {
    let (mut v, mut c) = (0.0, nalgebra::Vector3::zeros());
    for t in &m.triangles {
        let [a, b, d] = t.map(|i| m.positions[i as usize].coords);
        let vol = a.dot(&b.cross(&d)) / 6.0;
        v += vol;
        c += vol * (a + b + d) / 4.0;
    }
    let c = c / v;
    let rho = m
        .positions
        .iter()
        .map(|p| (p.coords - c).norm())
        .fold(0.0, f64::max);
    ([c.x, c.y, c.z], rho)
}

/// What it was: a 30 mm cylinder with `paper_closed`, whose stable grasps needed the SAH
/// thumb 10–16 mm inside the forefinger (issue 14); with the thumb stopping on the forefinger
/// that cylinder has none (ε = 0), so the test uses the demo mug, which this hand does grasp.
#[test]
fn plan_demo_mug_gives_stable_grasps_that_pass_the_independent_checks() {
    let dir = tempfile::tempdir().unwrap();
    let mug = graspdb_fixtures::demo_objects::mug();
    let mesh = dir.path().join("mug.off");
    write_off(&mesh, &mug);
    let v = plan_json(&mesh, "cylindrical");
    for key in ["object", "object_scale", "hand", "grasps", "reasons"] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["object"], "mug");
    assert_eq!(v["object_scale"], 1.0);
    // Seconds per stage, each measured (> 0: every stage ran) and within the process's life,
    // and the candidates that went through the final configuration.
    let t = &v["timings"];
    for stage in [
        "load",
        "descriptors",
        "hand_patch",
        "matching",
        "final_configuration",
    ] {
        let s = t[stage].as_f64().unwrap_or(-1.0);
        assert!(s > 0.0 && s < 600.0, "timings.{stage} = {s}: {t}");
    }
    assert_eq!(t["candidates"], v["candidates"], "{t}");
    let stable = grasp_checks::stable_grasps(&v);
    assert!(!stable.is_empty(), "no stable grasp: {}", v["reasons"]);
    // Every superellipsoid of the hand file is in `bodies`.
    let text = std::fs::read_to_string(sah()).unwrap();
    let model = graspdb_schema::HandModel::from_toml_str(&text, "sah.toml").unwrap();
    let body_count: usize = model.links.iter().map(|l| l.bodies.len()).sum();
    let positions: Vec<[f64; 3]> = mug.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let points = penetration::surface_points(&positions, &mug.triangles, 0.0005);
    let (centre, rho) = centroid_and_radius(&mug);
    for g in &stable {
        for key in GRASP_KEYS.iter().chain(&["contacts", "bodies"]) {
            assert!(g.get(key).is_some(), "grasp without {key}: {g}");
        }
        assert_eq!(g["preshape"], "cylindrical");
        assert_eq!(g["bodies"].as_array().unwrap().len(), body_count);
        for b in g["bodies"].as_array().unwrap() {
            for key in ["link", "pose", "semi_axes", "exponents"] {
                assert!(b.get(key).is_some(), "body without {key}: {b}");
            }
        }
        penetration::assert_penetration_free(g, &points, 0.0005);
        // The check is not vacuous: the same hand pushed 10 mm into the object along its first
        // contact's inward normal must penetrate.
        let n: Vec<f64> = g["contacts"][0]["normal"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let mut pushed = penetration::bodies_of(g);
        for b in &mut pushed {
            for (t, nk) in b.translation.iter_mut().zip(&n) {
                *t -= 0.01 * nk;
            }
        }
        assert!(penetration::deepest(&pushed, &points).0 > 0.0005);
        let eps = g["epsilon"].as_f64().unwrap();
        assert!(eps > 1e-3);
        let recomputed = grasp_checks::quality_epsilon(dir.path(), g, centre, rho);
        assert!(recomputed > 1e-3, "quality gives ε = {recomputed}");
        // Same contacts, same model: the same ε up to the mesh centroid's discretisation.
        assert!(
            (recomputed - eps).abs() <= 0.02 * eps,
            "plan ε {eps}, quality ε {recomputed}"
        );
    }
}

#[test]
fn plan_oversized_sphere_says_there_is_no_stable_grasp_and_why() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("ball.off");
    write_off(
        &mesh,
        &graspdb_fixtures::analytic_meshes::icosphere(0.5, 2000),
    );
    let v = plan_json(&mesh, "paper_closed");
    assert!(
        v["grasps"]
            .as_array()
            .unwrap()
            .iter()
            .all(|g| g["stable"] == false),
        "{v}"
    );
    let first = v["reasons"][0].as_str().unwrap();
    assert!(
        first.starts_with("no stable grasp: hand cannot open wide enough"),
        "{first}"
    );
    // Text mode prints the reason on stdout and still exits 0.
    let out = graspdb()
        .args(["plan", "--samples", "150", "--candidates", "12"])
        .args(["--preshape", "paper_closed", "--hand"])
        .arg(sah())
        .arg("--mesh")
        .arg(&mesh)
        .output()
        .unwrap();
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("hand cannot open wide enough"), "{text}");
}

#[test]
fn plan_broken_mesh_is_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let sah = sah();
    let args = [
        "plan",
        "--preshape",
        "paper_closed",
        "--hand",
        sah.to_str().unwrap(),
    ];
    assert_truncated_mesh_refused(dir.path(), "broken_thing.off", &args);
}

#[test]
fn plan_rejects_unusable_stage_parameters() {
    for (flag, value) in [
        ("--contact-distance", "0"),
        ("--mu", "-1"),
        ("--cone-edges", "2"),
        // Regression: 0 was taken, and the plan said matching produced no placement.
        ("--candidates", "0"),
    ] {
        let out = graspdb()
            .args(["plan", "--preshape", "paper_closed", "--mesh", "x.off"])
            .arg(format!("{flag}={value}"))
            .arg("--hand")
            .arg(sah())
            .output()
            .unwrap();
        assert!(!out.status.success(), "{flag} {value} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(flag), "{flag}: {err}");
    }
}

/// Issue #5's "done when": `plan` on the paper's mug and elephant (scaled to 30 cm) gives
/// stable grasps, each passing the independent penetration check against the file's own
/// surface scaled as the JSON says. Skipped, with the reason printed, without `../shared`.
#[test]
fn plan_paper_objects_give_verified_stable_grasps() {
    // The paper's mug with `cylindrical`: with `paper_closed` its 2 placements at 300 samples
    // are not force closure since the SAH thumb stopped passing through the forefinger
    // (issue 14; 2 stable `paper_closed` grasps appear at 1000 samples).
    for (file, preshape) in [
        ("meshes/mug_laas_move3d.off", "cylindrical"),
        ("meshes/elephant_cgal.off", "paper_closed"),
    ] {
        let Some(path) = graspdb_fixtures::shared_data::shared_file(file) else {
            return;
        };
        let out = graspdb()
            .args(["plan", "--json", "-k", "50", "--samples", "300"])
            .args(["--candidates", "20", "--longest-side", "0.3"])
            .args(["--preshape", preshape, "--hand"])
            .arg(sah())
            .arg("--mesh")
            .arg(&path)
            .output()
            .unwrap();
        let v = json(&out);
        let points = grasp_checks::reply_surface(&path, &v).points;
        let stable = grasp_checks::stable_grasps(&v);
        assert!(
            !stable.is_empty(),
            "{file}: no stable grasp: {}",
            v["reasons"]
        );
        for g in stable {
            penetration::assert_penetration_free(g, &points, 0.0005);
        }
    }
}
