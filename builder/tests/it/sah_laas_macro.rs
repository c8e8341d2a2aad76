//! The SAH's kinematics are the LAAS Move3D macro's (issue 14): every joint of
//! `data/hands/sah.toml` sits where `SAHandRight_robot.macro` puts it, turns about the same
//! world axis in the same sense, and has the same range. The macro is parsed here and its
//! chain composed with 4×4 matrices of this file's own, sharing nothing with
//! `HandKinematics` but the joint values.
//!
//! Move3D conventions used (the macro does not state them; the link meshes pin them down, and
//! `macro_frames_match_the_link_meshes_at_rest` checks that they do):
//! - each joint's frame is relative to its previous joint's (`p3d_set_pos_relative`), and a
//!   joint turns about the z axis of its frame;
//! - `p3d_set_pos_mat` gives that frame row by row; `p3d_set_pos_axe x y z ax ay az` gives a
//!   translation and the shortest-arc rotation taking z to the axis, with the half-turn about y
//!   for the axis −z;
//! - the link meshes and graspdb's palm frame are the macro's frame after libmove3d's axis swap
//!   x' = −y, y' = z, z' = −x.
//!
//! Skipped, with the reason printed, when `../shared/data` is absent.

use graspdb_builder::hand::HandKinematics;
use graspdb_schema::HandModel;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

/// graspdb joint ← macro joint.
const JOINTS: &[(&str, &str)] = &[
    ("thumb_rot", "fingerJointThumbRotation_0"),
    ("thumb_abd", "fingerJointThumbBase_0"),
    ("thumb_prox", "fingerJointThumbProx_0"),
    ("thumb_mid", "fingerJointThumbMid_0"),
    ("thumb_dist", "fingerJointThumbDist_0"),
    ("fore_abd", "fingerJointForeBase_0"),
    ("fore_prox", "fingerJointForeProx_0"),
    ("fore_mid", "fingerJointForeMid_0"),
    ("fore_dist", "fingerJointForeDist_0"),
    ("middle_abd", "fingerJointMiddleBase_0"),
    ("middle_prox", "fingerJointMiddleProx_0"),
    ("middle_mid", "fingerJointMiddleMid_0"),
    ("middle_dist", "fingerJointMiddleDist_0"),
    ("ring_abd", "fingerJointRingBase_0"),
    ("ring_prox", "fingerJointRingProx_0"),
    ("ring_mid", "fingerJointRingMid_0"),
    ("ring_dist", "fingerJointRingDist_0"),
];

/// One `p3d_beg_desc_jnt … p3d_end_desc` block.
struct MacroJoint {
    name: String,
    prev: usize,
    /// The frame relative to the previous joint's.
    placement: Matrix4<f64>,
    range_deg: (f64, f64),
}

fn numbers(rest: &str) -> Vec<f64> {
    rest.split_whitespace()
        .map(|t| t.parse::<f64>().unwrap())
        .collect()
}

fn translation(t: Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&t);
    m
}

fn rotation(r: Matrix3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    m
}

/// Rodrigues' formula: the rotation by `angle` about the unit `axis`.
fn axis_angle(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = Matrix3::new(
        0.0, -axis.z, axis.y, axis.z, 0.0, -axis.x, -axis.y, axis.x, 0.0,
    );
    Matrix3::identity() + k * angle.sin() + k * k * (1.0 - angle.cos())
}

/// The frame `p3d_set_pos_axe` makes: z along `axis`.
fn frame_with_z_along(axis: Vector3<f64>) -> Matrix3<f64> {
    let a = axis.normalize();
    let z = Vector3::z();
    let c = z.dot(&a);
    if c < -1.0 + 1e-12 {
        return axis_angle(Vector3::y(), std::f64::consts::PI);
    }
    let v = z.cross(&a);
    if v.norm() < 1e-12 {
        return Matrix3::identity();
    }
    axis_angle(v.normalize(), c.acos())
}

fn parse_macro(text: &str) -> Vec<MacroJoint> {
    let mut joints = Vec::new();
    let mut current: Option<MacroJoint> = None;
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('#') {
            continue;
        }
        let (key, rest) = line.split_once(char::is_whitespace).unwrap_or((line, ""));
        match key {
            "p3d_beg_desc_jnt" => {
                current = Some(MacroJoint {
                    name: String::new(),
                    prev: 0,
                    placement: Matrix4::identity(),
                    range_deg: (0.0, 0.0),
                })
            }
            "p3d_end_desc" => {
                if let Some(j) = current.take() {
                    joints.push(j);
                }
            }
            _ => {
                let Some(j) = current.as_mut() else { continue };
                match key {
                    "p3d_set_name" => j.name = rest.trim().to_string(),
                    "p3d_set_prev_jnt" => j.prev = rest.trim().parse().unwrap(),
                    "p3d_set_pos_axe" => {
                        let n = numbers(rest);
                        j.placement = translation(Vector3::new(n[0], n[1], n[2]))
                            * rotation(frame_with_z_along(Vector3::new(n[3], n[4], n[5])));
                    }
                    "p3d_set_pos_mat" => {
                        let n = numbers(rest);
                        j.placement = Matrix4::from_row_slice(&n[..16]);
                    }
                    "p3d_set_dof_vmin" => j.range_deg.0 = numbers(rest)[0],
                    "p3d_set_dof_vmax" => j.range_deg.1 = numbers(rest)[0],
                    _ => {}
                }
            }
        }
    }
    joints
}

/// libmove3d's axis swap from the macro frame to the mesh (and graspdb palm) frame.
fn axis_swap() -> Matrix4<f64> {
    rotation(Matrix3::new(
        0.0, -1.0, 0.0, //
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0,
    ))
}

/// World frames of every macro joint (1-based like the macro's `#Jn`; 0 = the world) after
/// turning joint n by `q_deg[n]` degrees about its z axis.
fn macro_frames(joints: &[MacroJoint], q_deg: &[f64]) -> Vec<Matrix4<f64>> {
    let mut frames = vec![Matrix4::identity(); joints.len() + 1];
    for (i, j) in joints.iter().enumerate() {
        let n = i + 1;
        let turn = rotation(axis_angle(Vector3::z(), q_deg[n].to_radians()));
        frames[n] = frames[j.prev] * j.placement * turn;
    }
    frames.iter().map(|f| axis_swap() * f).collect()
}

fn sah() -> (HandModel, HandKinematics) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let model =
        HandModel::from_toml_str(&std::fs::read_to_string(path).unwrap(), "sah.toml").unwrap();
    let kin = HandKinematics::new(&model).unwrap();
    (model, kin)
}

fn laas_macro() -> Option<Vec<MacroJoint>> {
    let path = graspdb_fixtures::shared_data::shared_file(
        "hands/sah_laas_move3d/SAHandRight_robot.macro",
    )?;
    Some(parse_macro(&std::fs::read_to_string(path).unwrap()))
}

fn macro_index(joints: &[MacroJoint], name: &str) -> usize {
    1 + joints
        .iter()
        .position(|j| j.name == name)
        .unwrap_or_else(|| panic!("the macro has no joint {name}"))
}

/// For random joint values inside the limits, every joint's world origin and axis agree. The
/// tolerance is the macro's: it prints its matrices to 7 digits, orthonormal to ~6e-8.
#[test]
fn every_sah_joint_sits_and_turns_where_the_laas_macro_puts_it() {
    let Some(mjoints) = laas_macro() else { return };
    let (model, kin) = sah();
    let mut rng = graspdb_builder::rng::SplitMix64::new(14);
    for trial in 0..50 {
        let mut q = vec![0.0; kin.joint_count()];
        let mut q_deg = vec![0.0; mjoints.len() + 1];
        for &(ours, theirs) in JOINTS {
            let j = kin.joint_index(ours).unwrap();
            let [lo, hi] = model.joints[j].limits;
            let v = if trial == 0 { 0.0 } else { rng.uniform(lo, hi) };
            q[j] = v;
            q_deg[macro_index(&mjoints, theirs)] = v.to_degrees();
        }
        // The macro couples each distal joint to its middle joint 1:1; so does the hand file.
        kin.apply_couplings(&mut q);
        for f in ["thumb", "fore", "middle", "ring"] {
            let (mid, dist) = (format!("{f}_mid"), format!("{f}_dist"));
            let m = JOINTS.iter().find(|p| p.0 == mid).unwrap().1;
            let d = JOINTS.iter().find(|p| p.0 == dist).unwrap().1;
            q_deg[macro_index(&mjoints, d)] = q_deg[macro_index(&mjoints, m)];
        }
        let frames = macro_frames(&mjoints, &q_deg);
        let poses = kin.link_poses(&q);
        for &(ours, theirs) in JOINTS {
            let j = kin.joint_index(ours).unwrap();
            let joint = &model.joints[j];
            let child = kin.link_index(&joint.child).unwrap();
            let f = frames[macro_index(&mjoints, theirs)];
            let origin: Vector3<f64> = f.fixed_view::<3, 1>(0, 3).into();
            let axis: Vector3<f64> = f.fixed_view::<3, 1>(0, 2).into();
            let got_origin = poses[child].translation.vector;
            let a = joint.axis;
            let got_axis = poses[child].rotation * Vector3::new(a[0], a[1], a[2]).normalize();
            assert!(
                (got_origin - origin).norm() < 1e-6,
                "trial {trial} {ours}: origin {got_origin:?} vs the macro's {origin:?}"
            );
            assert!(
                (got_axis - axis).norm() < 1e-6,
                "trial {trial} {ours}: axis {got_axis:?} vs the macro's {axis:?}"
            );
        }
    }
}

#[test]
fn every_sah_joint_range_is_the_laas_macros() {
    let Some(mjoints) = laas_macro() else { return };
    let (model, kin) = sah();
    for &(ours, theirs) in JOINTS {
        let j = &model.joints[kin.joint_index(ours).unwrap()];
        let [lo, hi] = j.limits;
        let (mlo, mhi) = mjoints[macro_index(&mjoints, theirs) - 1].range_deg;
        assert!(
            (lo.to_degrees() - mlo).abs() < 1e-6 && (hi.to_degrees() - mhi).abs() < 1e-6,
            "{ours}: [{}, {}]° vs the macro's [{mlo}, {mhi}]°",
            lo.to_degrees(),
            hi.to_degrees()
        );
    }
}

/// The conventions above are the ones that put the macro's joints inside the LAAS link
/// meshes at the zero configuration: each finger's base, middle and distal joints lie within
/// the bounding box of the two link meshes that meet there.
#[test]
fn macro_frames_match_the_link_meshes_at_rest() {
    let Some(mjoints) = laas_macro() else { return };
    let Some(dir) = graspdb_fixtures::shared_data::shared_data_dir() else {
        return;
    };
    let frames = macro_frames(&mjoints, &vec![0.0; mjoints.len() + 1]);
    let bbox = |stem: &str| {
        let path = dir.join(format!(
            "hands/sah_laas_move3d/links/SAHandRight_{stem}.off"
        ));
        let mesh = graspdb_builder::mesh::io::load_mesh(&path).unwrap().mesh;
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &mesh.positions {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
        (lo, hi)
    };
    for (finger, macro_finger) in [
        ("thumbFinger", "Thumb"),
        ("foreFinger", "Fore"),
        ("middleFinger", "Middle"),
        ("ringFinger", "Ring"),
    ] {
        for (joint, near, far) in [
            ("Base", "Base", "PhaProx"),
            ("Mid", "PhaProx", "PhaMid"),
            ("Dist", "PhaMid", "PhaDist"),
        ] {
            let f = frames[macro_index(&mjoints, &format!("fingerJoint{macro_finger}{joint}_0"))];
            let p = Vector4::from(f.column(3)).xyz();
            let (a, b) = (
                bbox(&format!("{finger}{near}")),
                bbox(&format!("{finger}{far}")),
            );
            let (lo, hi) = (a.0.inf(&b.0), a.1.sup(&b.1));
            assert!(
                (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]),
                "{finger} {joint}: the macro's joint {p:?} lies outside meshes {lo:?}..{hi:?}"
            );
        }
    }
}
