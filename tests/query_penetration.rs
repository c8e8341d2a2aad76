//! Issue #6's "done when": every stable grasp that `graspdb query --json` returns from a store
//! built by the real binary passes the independent penetration check
//! (tests/common/penetration.rs) against the object's own surface, and its ε recomputed by
//! `graspdb quality` from the returned contacts is > 0.

#[path = "common/penetration.rs"]
mod penetration;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn graspdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_graspdb"))
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "status {:?}\nstdout {}\nstderr {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Volume centroid and largest vertex distance from it of a closed, outward mesh (divergence
/// theorem over the tetrahedra to the origin): the pipeline's torque centre and scale,
/// computed here independently.
fn centroid_and_radius(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> ([f64; 3], f64) {
    let (mut vol, mut c) = (0.0, [0.0; 3]);
    for t in triangles {
        let [a, b, d] = t.map(|i| positions[i as usize]);
        let v = (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0])
            + a[2] * (b[0] * d[1] - b[1] * d[0]))
            / 6.0;
        vol += v;
        for k in 0..3 {
            c[k] += v * (a[k] + b[k] + d[k]) / 4.0;
        }
    }
    let c = c.map(|x| x / vol);
    let rho = positions
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    (c, rho)
}

#[test]
fn query_json_stable_grasps_of_the_demo_mug_pass_the_independent_checks() {
    let dir = tempfile::tempdir().unwrap();
    let store = dir.path().join("store");
    let mug = repo("data/objects/demo_mug.ply");
    let out = graspdb()
        .args(["build", "--samples", "150", "--jobs", "1"])
        .args(["--preshape", "paper_closed", "--preshape", "cylindrical"])
        .arg("--store")
        .arg(&store)
        .arg("--hand")
        .arg(repo("data/hands/sah.toml"))
        .arg("--objects")
        .arg(&mug)
        .output()
        .unwrap();
    ok(&out);
    let out = graspdb()
        .args([
            "query", "--json", "-k", "50", "--object", "demo_mug", "--store",
        ])
        .arg(&store)
        .output()
        .unwrap();
    ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let scale = v["object_scale"].as_f64().unwrap();
    // The object's surface as the file gives it, scaled as the store says (about the origin).
    let mesh = graspdb_builder::mesh::io::load_mesh(&mug).unwrap().mesh;
    let positions: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .map(|p| [p.x * scale, p.y * scale, p.z * scale])
        .collect();
    let points = penetration::surface_points(&positions, &mesh.triangles, 0.0007);
    let (centre, rho) = centroid_and_radius(&positions, &mesh.triangles);
    let stable: Vec<_> = v["grasps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| g["stable"] == true)
        .collect();
    assert!(!stable.is_empty(), "no stable grasp in the store: {v}");
    for g in stable {
        penetration::assert_penetration_free(g, &points, 0.0005);
        let f = dir.path().join(format!("contacts_{}.json", g["rank"]));
        std::fs::write(&f, penetration::contacts_file_text(g)).unwrap();
        let out = graspdb()
            .args(["quality", "--json", "--torque-scale"])
            .arg(rho.to_string())
            .arg("--centre")
            .arg(format!("{},{},{}", centre[0], centre[1], centre[2]))
            .arg("--contacts")
            .arg(&f)
            .output()
            .unwrap();
        ok(&out);
        let q: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let eps = q["epsilon"].as_f64().unwrap();
        assert!(eps > 0.0, "grasp {}: quality gives ε = {eps}", g["rank"]);
        let stored = g["epsilon"].as_f64().unwrap();
        assert!(
            (eps - stored).abs() <= 0.02 * stored,
            "grasp {}: stored ε {stored}, recomputed {eps}",
            g["rank"]
        );
    }
}
