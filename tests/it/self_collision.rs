//! Grasps a real hand can execute (issue 14): no hand in `data/hands` self-penetrates in any
//! preshape, a preshape that does is refused naming the pair, and the stable grasps `plan`
//! returns on every mesh of `../shared/data/meshes` have no two bodies of unjoined links
//! overlapping deeper than 0.5 mm, and every contact within 1 mm of the hand. Overlap and
//! contact distance are measured by tests/common/penetration.rs, which samples the
//! inside-outside function itself and shares no code with the builder's collision model.

use crate::common::penetration;
use crate::common::{cli, grasp_checks};

use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_schema::HandModel;
use std::path::PathBuf;

fn hands_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/data/hands"))
}

fn load(path: &std::path::Path) -> HandModel {
    let text = std::fs::read_to_string(path).unwrap();
    HandModel::from_toml_str(&text, &path.display().to_string()).unwrap()
}

/// The bodies of a preshape as the JSON would give them (forward kinematics only; the
/// overlap is measured by the independent checker).
fn preshape_bodies(kin: &HandKinematics, preshape: &str) -> Vec<penetration::Body> {
    let q = kin.preshape(preshape).unwrap();
    kin.bodies(&q)
        .into_iter()
        .map(|b| {
            let t = b.pose.translation.vector;
            let r = b.pose.rotation.quaternion();
            penetration::Body {
                link: kin.model().links[b.link as usize].name.clone(),
                translation: [t.x, t.y, t.z],
                rotation: [r.i, r.j, r.k, r.w],
                semi_axes: b.shape.semi_axes,
                exponents: b.shape.exponents,
            }
        })
        .collect()
}

#[test]
fn no_preshape_of_any_hand_in_data_hands_self_penetrates() {
    let mut checked = 0;
    for entry in std::fs::read_dir(hands_dir()).unwrap() {
        let path = entry.unwrap().path();
        // Overlays (`*.overlay.toml`) are hand-import inputs, not hand files.
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !name.ends_with(".toml") || name.ends_with(".overlay.toml") {
            continue;
        }
        let model = load(&path);
        let kin = HandKinematics::new(&model)
            .unwrap_or_else(|e| panic!("{}: refused: {e}", path.display()));
        let pairs = penetration::checked_link_pairs(&model);
        for p in &model.preshapes {
            let bodies = preshape_bodies(&kin, &p.name);
            let (d, a, b) = penetration::deepest_self_overlap(&bodies, &pairs, 0.0005, 0.0005);
            assert!(
                d <= 0.0005,
                "{} {}: links {a} and {b} overlap by {:.2} mm",
                path.display(),
                p.name,
                d * 1e3
            );
            checked += 1;
        }
    }
    assert!(checked >= 7, "only {checked} preshapes checked");
}

/// What broke: the SAH's `paper_closed` with the thumb at 90°/0°/30°/30° put the thumb 15 mm
/// deep through the forefinger, and the hand loaded anyway.
#[test]
fn thumb_through_the_forefinger_is_refused_naming_the_pair() {
    let text = std::fs::read_to_string(hands_dir().join("sah.toml")).unwrap();
    let mut model = HandModel::from_toml_str(&text, "sah.toml").unwrap();
    let p = model
        .preshapes
        .iter_mut()
        .find(|p| p.name == "paper_closed")
        .unwrap();
    for (j, v) in [
        ("thumb_rot", std::f64::consts::FRAC_PI_2),
        ("thumb_abd", 0.0),
        ("thumb_prox", std::f64::consts::FRAC_PI_6),
        ("thumb_mid", std::f64::consts::FRAC_PI_6),
    ] {
        p.joints.insert(j.to_string(), v);
    }
    // The independent checker agrees that this preshape self-penetrates.
    let kin = HandKinematics::resolve(&model).unwrap();
    let bodies = preshape_bodies(&kin, "paper_closed");
    let pairs = penetration::checked_link_pairs(&model);
    let (d, _, _) = penetration::deepest_self_overlap(&bodies, &pairs, 0.001, 0.002);
    assert!(d > 0.002, "independent overlap only {d}");
    let err = graspdb_builder::hand::self_penetration::check_preshapes(&kin)
        .unwrap_err()
        .to_string();
    assert!(err.contains("paper_closed"), "{err}");
    assert!(
        err.contains("\"thumb_") && err.contains("\"fore_"),
        "the error names the pair: {err}"
    );
}

#[test]
fn allowed_pair_naming_an_unknown_link_is_refused() {
    let text = std::fs::read_to_string(hands_dir().join("sah.toml")).unwrap()
        + "\n[[self_collision.allow]]\nlinks = [\"palm\", \"pinky_proximal\"]\n";
    let err = HandModel::from_toml_str(&text, "sah.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("self_collision.allow") && err.contains("pinky_proximal"),
        "{err}"
    );
}

/// Every mesh of `../shared/data/meshes`, scaled to 30 cm, every SAH preshape, coarse
/// settings (the test profile): every stable grasp passes the independent body–body check
/// and has every contact within 1 mm of a body (the default contact distance).
#[test]
fn stable_grasps_on_every_shared_mesh_neither_self_penetrate_nor_touch_from_afar() {
    let Some(dir) = graspdb_fixtures::shared_data::shared_data_dir() else {
        return;
    };
    let sah = hands_dir().join("sah.toml");
    let pairs = penetration::checked_link_pairs(&load(&sah));
    let mut meshes: Vec<PathBuf> = std::fs::read_dir(dir.join("meshes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension()
                .is_some_and(|e| ["off", "obj", "ply", "stl"].contains(&e.to_str().unwrap_or("")))
        })
        .collect();
    meshes.sort();
    let mut stable_total = 0;
    for mesh in &meshes {
        for preshape in ["paper_closed", "paper_open", "cylindrical", "wide_open"] {
            let v = cli::json(
                &cli::graspdb()
                    .args(["plan", "--json", "-k", "50", "--samples", "120"])
                    .args(["--candidates", "10", "--palm-samples", "150"])
                    .args(["--longest-side", "0.3", "--preshape", preshape, "--hand"])
                    .arg(&sah)
                    .arg("--mesh")
                    .arg(mesh)
                    .output()
                    .unwrap(),
            );
            for g in grasp_checks::stable_grasps(&v) {
                penetration::assert_no_self_overlap(g, &pairs, 0.0005, 0.0005);
                let far = penetration::farthest_contact(g);
                assert!(
                    far <= 0.001 + 1e-9,
                    "{} {preshape} rank {}: a contact lies {:.3} mm from the hand",
                    mesh.display(),
                    g["rank"],
                    far * 1e3
                );
                stable_total += 1;
            }
        }
    }
    eprintln!(
        "{} meshes × 4 preshapes: {stable_total} stable grasps checked",
        meshes.len()
    );
    // Not vacuous: the hand does grasp some of these objects stably.
    assert!(stable_total > 0, "no stable grasp on any shared mesh");
}
