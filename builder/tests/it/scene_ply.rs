//! The PLY export, read back by `ply-rs-bw`.

use graspdb_builder::scene::ply::ply_bytes;
use graspdb_builder::scene::primitives::{arrow, uv_sphere};
use graspdb_builder::scene::{palette, Scene};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

fn float(e: &DefaultElement, key: &str) -> f64 {
    match e.get(key) {
        Some(Property::Float(v)) => f64::from(*v),
        other => panic!("{key}: {other:?}"),
    }
}

fn uchar(e: &DefaultElement, key: &str) -> u8 {
    match e.get(key) {
        Some(Property::UChar(v)) => *v,
        other => panic!("{key}: {other:?}"),
    }
}

#[test]
fn ply_reread_has_every_part_merged_in_the_scene_frame_with_its_colour() {
    let mut scene = Scene::new();
    let object = uv_sphere(0.05, 12, 8);
    scene.add(
        "object",
        object.clone(),
        palette::OBJECT,
        Isometry3::identity(),
    );
    let pose = Isometry3::from_parts(
        Translation3::new(0.2, 0.0, -0.1),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0),
    );
    let hand = uv_sphere(0.03, 6, 4);
    scene.add("hand", hand.clone(), palette::HAND, pose);
    let arr = arrow(&Point3::new(0.05, 0.0, 0.0), &Vector3::x(), 0.02, 0.001, 8).unwrap();
    scene.add(
        "normal",
        arr.clone(),
        palette::NORMAL,
        Isometry3::identity(),
    );

    let bytes = ply_bytes(&scene).unwrap();
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut bytes.as_slice())
        .unwrap();
    let vertices = &ply.payload["vertex"];
    let faces = &ply.payload["face"];
    let nv = object.positions.len() + hand.positions.len() + arr.positions.len();
    let nf = object.triangles.len() + hand.triangles.len() + arr.triangles.len();
    assert_eq!(vertices.len(), nv);
    assert_eq!(faces.len(), nf);

    // Hand vertices come after the object's, moved by the hand's pose, in the hand colour.
    let base = object.positions.len();
    for (k, p) in hand.positions.iter().enumerate() {
        let v = &vertices[base + k];
        let expect = pose * p;
        let got = Point3::new(float(v, "x"), float(v, "y"), float(v, "z"));
        assert!((got - expect).norm() < 1e-6);
        let n = pose.rotation * hand.normals[k];
        let got_n = Vector3::new(float(v, "nx"), float(v, "ny"), float(v, "nz"));
        assert!((got_n - n).norm() < 1e-6);
        assert_eq!(
            [
                uchar(v, "red"),
                uchar(v, "green"),
                uchar(v, "blue"),
                uchar(v, "alpha")
            ],
            [230, 115, 38, 255]
        );
    }
    assert_eq!(uchar(&vertices[0], "red"), (0.62f32 * 255.0).round() as u8);
    // Face indices of a later part are offset by the vertices before it.
    let offset = object.positions.len() + hand.positions.len();
    let last = match faces[nf - 1].get("vertex_indices") {
        Some(Property::ListInt(v)) => v.clone(),
        other => panic!("{other:?}"),
    };
    let t = arr.triangles[arr.triangles.len() - 1];
    assert_eq!(
        last,
        t.iter()
            .map(|&i| (i as usize + offset) as i32)
            .collect::<Vec<_>>()
    );
}
