//! Issue #13's "done when" for the parallel jaw, through the binary: `graspdb plan` with the
//! shipped Franka hand finds stable grasps on the YCB banana and bleach bottle at their real
//! size, and each one is checked here with code that shares nothing with the pipeline:
//! - no hand body deeper than 0.5 mm in the object's surface (`common::penetration`, sampled
//!   from the mesh file), and no two links that must stay apart overlapping by more;
//! - every contact within 1 mm of a body, and contacts on both fingers: the object is held
//!   between the jaws, not pushed by one;
//! - ε recomputed by `graspdb quality` from the printed contacts, with the torque centre and
//!   scale computed here.
//!
//! Skipped with a printed reason when `../shared/data` is absent.

use crate::common::{cli, grasp_checks, penetration};
use std::path::Path;

#[test]
fn franka_plans_grasps_held_between_both_jaws_that_pass_the_independent_checks() {
    let hand = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/hands/franka_hand.toml");
    let model = graspdb_schema::HandModel::from_toml_str(
        &std::fs::read_to_string(&hand).unwrap(),
        "franka_hand.toml",
    )
    .unwrap();
    let pairs = penetration::checked_link_pairs(&model);
    let dir = tempfile::tempdir().unwrap();
    for object in ["banana_ycb011.obj", "bleach_bottle_ycb021.obj"] {
        let Some(mesh) = graspdb_fixtures::shared_data::shared_file(&format!("meshes/{object}"))
        else {
            return;
        };
        let v = cli::json(
            &cli::graspdb()
                .args(["plan", "--json", "-k", "50", "--preshape", "open", "--hand"])
                .arg(&hand)
                .arg("--mesh")
                .arg(&mesh)
                .output()
                .unwrap(),
        );
        // The files are in metres: planned as given (scale 1), which the reply says.
        let scale = v["object_scale"].as_f64().unwrap();
        let (positions, triangles) = grasp_checks::scaled_mesh(&mesh, scale);
        let points = penetration::surface_points(&positions, &triangles, 0.0007);
        let (centre, rho) = grasp_checks::centroid_and_radius(&positions, &triangles);
        let stable = grasp_checks::stable_grasps(&v);
        println!("{object}: {} stable grasps", stable.len());
        assert!(!stable.is_empty(), "{object}: no stable grasp: {v}");
        for g in stable {
            let rank = &g["rank"];
            penetration::assert_penetration_free(g, &points, 0.0005);
            penetration::assert_no_self_overlap(g, &pairs, 0.0005, 0.0005);
            let far = penetration::farthest_contact(g);
            assert!(
                far <= 0.001 + 1e-9,
                "{object} rank {rank}: contact {far} m away"
            );
            for finger in ["left_finger", "right_finger"] {
                let touching = g["contacts"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .any(|c| c["link"] == finger);
                assert!(touching, "{object} rank {rank}: {finger} touches nothing");
            }
            let eps = grasp_checks::quality_epsilon(dir.path(), g, centre, rho);
            let printed = g["epsilon"].as_f64().unwrap();
            assert!(
                (eps - printed).abs() <= 0.02 * printed,
                "{object} rank {rank}: printed ε {printed}, recomputed {eps}"
            );
        }
    }
}
