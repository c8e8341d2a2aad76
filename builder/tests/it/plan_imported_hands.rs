//! Issue #13's "done when": the whole pipeline (what `graspdb plan` runs) with an imported
//! hand finds at least one stable grasp on the YCB banana and bleach bottle at their real
//! size (the files are in metres: the banana is 18 cm long, the bottle 25 cm tall), with the
//! default parameters. Each hand's preshapes are tried in the order of its file until one
//! gives a stable grasp. Every stable grasp's ε is recomputed from its contacts by the
//! stability code and must agree. The hand files are the shipped ones, which
//! `hand_import_fit.rs` checks are exactly what `hand-import` makes from the descriptions with
//! the shipped overlays. Skipped with a printed reason when `../shared/data` is absent.
//!
//! All four shipped imported hands are asserted. The Franka hand, a parallel jaw, is placed on
//! antipodal point pairs instead of by its hand patch, which is convex at R = 30 mm
//! (docs/design/matching.md §7).
use graspdb_builder::collision::ObjectModel;
use graspdb_builder::hand::HandKinematics;
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::pipeline::{contact_pairs, friction_model, plan_object};
use graspdb_builder::stability::{grasp_quality, is_stable};
use graspdb_schema::hand::HandModel;
use graspdb_schema::params::BuildParameters;
use std::path::Path;

fn hand(file: &str) -> HandKinematics {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/hands")
        .join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    HandKinematics::new(&HandModel::from_toml_str(&text, file).unwrap()).unwrap()
}

/// Plans `hand_file` on both objects and returns, per object, the first stable grasp found.
fn run(hand_file: &str) -> Vec<graspdb_schema::grasp::Grasp> {
    let mut firsts = Vec::new();
    let params = BuildParameters::default();
    let kin = hand(hand_file);
    for object in [
        "meshes/banana_ycb011.obj",
        "meshes/bleach_bottle_ycb021.obj",
    ] {
        let Some(path) = graspdb_fixtures::shared_data::shared_file(object) else {
            return firsts;
        };
        let mesh = load_mesh(&path).unwrap().mesh;
        let model = ObjectModel::new(&mesh, params.adjustment.surface_spacing).unwrap();
        let mut found = None;
        let mut tried = Vec::new();
        for p in &kin.model().preshapes {
            let plan = plan_object(&mesh, &kin, &p.name, &params, &Default::default()).unwrap();
            let stable: Vec<_> = plan.grasps.iter().filter(|g| g.stable).collect();
            println!(
                "{hand_file} on {object}, preshape {}: {} placements, {} grasps, {} stable; {}",
                p.name,
                plan.placements.len(),
                plan.grasps.len(),
                stable.len(),
                plan.reasons.first().map_or("", String::as_str)
            );
            for g in &stable {
                let q = grasp_quality(
                    &contact_pairs(&g.contacts),
                    &friction_model(&params, &model),
                )
                .unwrap();
                assert!(
                    (q.epsilon - g.epsilon).abs() < 1e-6,
                    "{} vs {}",
                    q.epsilon,
                    g.epsilon
                );
                assert!(is_stable(q.epsilon));
            }
            tried.push(format!("{}: {}", p.name, plan.reasons.join("; ")));
            if let Some(g) = stable.first() {
                found = Some((p.name.clone(), (*g).clone()));
                break;
            }
        }
        let Some((preshape, grasp)) = found else {
            panic!("{hand_file}: no stable grasp on {object}: {tried:?}");
        };
        println!(
            "{hand_file} on {object}: stable with {preshape}, ε = {:.4}",
            grasp.epsilon
        );
        firsts.push(grasp);
    }
    firsts
}

#[test]
fn allegro_plans_stable_grasps_on_the_banana_and_the_bleach_bottle() {
    run("allegro.toml");
}

#[test]
fn barrett_plans_stable_grasps_on_the_banana_and_the_bleach_bottle() {
    run("barrett_bh8_urdf.toml");
}

#[test]
fn shadow_plans_stable_grasps_on_the_banana_and_the_bleach_bottle() {
    run("shadow.toml");
}

/// The Franka hand is a parallel jaw: it is placed on antipodal point pairs
/// (`matching::antipodal`) and its palm slid until both pads touch
/// (`adjustment::parallel_jaw`). A stable grasp must hold the object between both fingers (the
/// palm may touch it too).
#[test]
fn franka_plans_stable_grasps_on_the_banana_and_the_bleach_bottle() {
    let kin = hand("franka_hand.toml");
    let link = |name: &str| kin.link_index(name).unwrap() as u16;
    let fingers = [link("left_finger"), link("right_finger")];
    for g in run("franka_hand.toml") {
        for f in fingers {
            assert!(
                g.contacts.iter().any(|c| c.link == f),
                "no contact on link {f}: {:?}",
                g.contacts
            );
        }
    }
}
