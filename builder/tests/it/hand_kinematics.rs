//! Forward kinematics against poses computed by hand; couplings and limits.

use graspdb_builder::hand::HandKinematics;
use graspdb_schema::HandModel;
use nalgebra::{Point3, Rotation3, Vector3};

fn load(name: &str) -> HandModel {
    let path = format!("{}/../data/hands/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    HandModel::from_toml_str(&text, &path).unwrap()
}

const CHAIN: &str = include_str!("hands/chain.toml");

#[test]
fn two_link_chain_matches_hand_computation() {
    let model = HandModel::from_toml_str(CHAIN, "chain").unwrap();
    let kin = HandKinematics::new(&model).unwrap();
    for (q1, q2) in [
        (0.0, 0.0),
        (0.7, 0.3),
        (-2.0, -0.9),
        (std::f64::consts::FRAC_PI_2, 0.8),
    ] {
        let poses = kin.link_poses(&[q1, q2, 0.0]);
        // Tip point (0.3, 0, 0) of l2: T(0,0,0.1)·Rz(q1)·[T(0.2,0,0)·Ry(q2)·(0.3,0,0)].
        let r = 0.2 + 0.3 * q2.cos();
        let expected = Point3::new(q1.cos() * r, q1.sin() * r, 0.1 - 0.3 * q2.sin());
        let got = poses[2] * Point3::new(0.3, 0.0, 0.0);
        assert!(
            (got - expected).norm() < 1e-12,
            "{q1} {q2}: {got} vs {expected}"
        );
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), q1)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), q2);
        assert!((poses[2].rotation.to_rotation_matrix().matrix() - rot.matrix()).norm() < 1e-12);
        // Coupled joint: q3 = clamp(2·q2 + 0.1, ±0.5), whatever value was passed in.
        let q = kin.coupled(&[q1, q2, 9.0]);
        assert!((q[2] - (2.0 * q2 + 0.1).clamp(-0.5, 0.5)).abs() < 1e-15);
        let l3 = poses[3].rotation.to_rotation_matrix();
        let expected3 = rot * Rotation3::from_axis_angle(&Vector3::y_axis(), q[2]);
        assert!((l3.matrix() - expected3.matrix()).norm() < 1e-12);
    }
    // Limits: j2 clamps to 1.0 and its mimic to 0.5.
    assert_eq!(kin.coupled(&[0.0, 5.0, 0.0]), vec![0.0, 1.0, 0.5]);
    // Preshape: named joints set, the coupled one computed.
    let p = kin.preshape("p").unwrap();
    assert!((p[0] - 0.5).abs() < 1e-15 && (p[1] + 0.2).abs() < 1e-15);
    assert!((p[2] - (-0.3)).abs() < 1e-15);
    let err = kin.preshape("nope").unwrap_err().to_string();
    assert!(
        err.contains("nope") && err.contains("available: p"),
        "{err}"
    );
}

#[test]
fn sah_middle_finger_matches_hand_computation() {
    let model = load("sah.toml");
    let kin = HandKinematics::new(&model).unwrap();
    let link = |n: &str| kin.link_index(n).unwrap();
    let joint = |n: &str| kin.joint_index(n).unwrap();
    let (l1, l2) = (0.0678, 0.030);
    let base = Vector3::new(0.0, 0.16056, 0.003);
    for (abd, prox, mid) in [
        (0.0f64, 0.0f64, 0.0f64),
        (0.0, 30.0, 45.0),
        (10.0, 60.0, 20.0),
        (-12.0, -4.0, 75.0),
    ] {
        let (a, t1, t2) = (abd.to_radians(), prox.to_radians(), mid.to_radians());
        let mut q = vec![0.0; kin.joint_count()];
        q[joint("middle_abd")] = a;
        q[joint("middle_prox")] = t1;
        q[joint("middle_mid")] = t2;
        let poses = kin.link_poses(&q);
        // Flexion about −x turns +y towards −z (palmar); abduction turns about −z, the LAAS
        // macro's sense (positive turns +y towards +x).
        let planar = Vector3::new(
            0.0,
            l1 * t1.cos() + l2 * (t1 + t2).cos(),
            -l1 * t1.sin() - l2 * (t1 + t2).sin(),
        );
        let rz = Rotation3::from_axis_angle(&-Vector3::z_axis(), a);
        let expected = Point3::from(base + rz * planar);
        let got = Point3::from(poses[link("middle_distal")].translation.vector);
        assert!((got - expected).norm() < 1e-12, "{got} vs {expected}");
        // Distal = middle (1:1): the distal link is flexed by t1 + 2·t2 in total.
        let expected_rot = rz * Rotation3::from_axis_angle(&-Vector3::x_axis(), t1 + 2.0 * t2);
        let got_rot = poses[link("middle_distal")].rotation.to_rotation_matrix();
        assert!((got_rot.matrix() - expected_rot.matrix()).norm() < 1e-12);
        let c = kin.coupled(&q);
        assert_eq!(c[joint("middle_dist")], c[joint("middle_mid")]);
    }
}

#[test]
fn sah_preshapes_respect_couplings_and_limits() {
    for file in ["sah.toml", "barrett_bh8.toml"] {
        let model = load(file);
        let kin = HandKinematics::new(&model).unwrap();
        for p in &model.preshapes {
            let q = kin.preshape(&p.name).unwrap();
            for (j, v) in model.joints.iter().zip(&q) {
                assert!(
                    *v >= j.limits[0] && *v <= j.limits[1],
                    "{file} {} {}",
                    p.name,
                    j.name
                );
                if let Some(m) = &j.mimic {
                    let lead = q[kin.joint_index(&m.joint).unwrap()];
                    let want = (m.multiplier * lead + m.offset).clamp(j.limits[0], j.limits[1]);
                    assert!((v - want).abs() < 1e-15);
                }
            }
        }
    }
    let kin = HandKinematics::new(&load("sah.toml")).unwrap();
    assert_eq!(kin.joint_count(), 17);
    let free = kin
        .model()
        .joints
        .iter()
        .filter(|j| j.mimic.is_none())
        .count();
    assert_eq!(free, 13, "the SAH has 13 DOF");
}

/// A parallel jaw: two prismatic fingers, the second coupled to the first, moving along
/// opposite axes; joint values are metres.
const JAW: &str = include_str!("hands/jaw.toml");

#[test]
fn prismatic_jaw_translates_along_its_axis() {
    let model = HandModel::from_toml_str(JAW, "jaw").unwrap();
    assert_eq!(
        model.fingers[0].closes,
        graspdb_schema::hand::Closing::Decreasing
    );
    let kin = HandKinematics::new(&model).unwrap();
    for d in [0.0, 0.013, 0.04] {
        let poses = kin.link_poses(&[d, 0.0]);
        let left = poses[1] * Point3::origin();
        let right = poses[2] * Point3::origin();
        assert!((left - Point3::new(0.0, d, 0.05)).norm() < 1e-15, "{left}");
        assert!(
            (right - Point3::new(0.0, -d, 0.05)).norm() < 1e-15,
            "{right}"
        );
        // The opening is the distance between the finger frames: 2·d.
        assert!(((left - right).norm() - 2.0 * d).abs() < 1e-15);
        // Translation only: the left finger keeps the base orientation.
        assert!(poses[1].rotation.angle() < 1e-15);
    }
    // Limits in metres, and the coupled finger follows.
    assert_eq!(kin.coupled(&[0.1, 0.0]), vec![0.04, 0.04]);
    assert_eq!(kin.preshape("open").unwrap(), vec![0.04, 0.04]);
}
