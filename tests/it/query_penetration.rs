//! Issue #6's "done when": every stable grasp that `graspdb query --json` returns from a store
//! built by the real binary passes the independent penetration check
//! (tests/common/penetration.rs) against the object's own surface, and its ε recomputed by
//! `graspdb quality` from the returned contacts is > 0.

use crate::common::cli::{graspdb, json, ok};
use crate::common::grasp_checks;
use crate::common::penetration;

use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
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
    let v = json(&out);
    // The object's surface as the file gives it, scaled as the store says (about the origin).
    let grasp_checks::ReplySurface {
        positions,
        triangles,
        points,
    } = grasp_checks::reply_surface(&mug, &v);
    let (centre, rho) = grasp_checks::centroid_and_radius(&positions, &triangles);
    let stable = grasp_checks::stable_grasps(&v);
    assert!(!stable.is_empty(), "no stable grasp in the store: {v}");
    for g in stable {
        penetration::assert_penetration_free(g, &points, 0.0005);
        let eps = grasp_checks::quality_epsilon(dir.path(), g, centre, rho);
        assert!(eps > 0.0, "grasp {}: quality gives ε = {eps}", g["rank"]);
        let stored = g["epsilon"].as_f64().unwrap();
        assert!(
            (eps - stored).abs() <= 0.02 * stored,
            "grasp {}: stored ε {stored}, recomputed {eps}",
            g["rank"]
        );
    }
}
