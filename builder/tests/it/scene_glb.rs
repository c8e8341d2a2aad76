//! The glb export, read back by the independent `gltf` crate (which validates the file).

use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::scene::glb::glb_bytes;
use graspdb_builder::scene::primitives::uv_sphere;
use graspdb_builder::scene::{palette, ContactMarker, ContactStyle, Scene, SceneError};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn test_scene() -> Scene {
    let mut scene = Scene::new();
    scene.add(
        "object",
        uv_sphere(0.05, 20, 12),
        palette::OBJECT,
        Isometry3::identity(),
    );
    let pose = Isometry3::from_parts(
        Translation3::new(0.1, -0.02, 0.3),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.7),
    );
    scene.add("hand", uv_sphere(0.02, 8, 4), palette::HAND, pose);
    scene.add_contacts(
        "",
        &[
            ContactMarker {
                point: Point3::new(0.05, 0.0, 0.0),
                normal: Vector3::x(),
            },
            ContactMarker {
                point: Point3::new(0.0, 0.0, -0.05),
                normal: -Vector3::z(),
            },
        ],
        ContactStyle::for_extent(0.1),
    );
    scene
}

#[test]
fn glb_has_one_node_per_part_with_the_right_counts_bounds_and_colours() {
    let scene = test_scene();
    let bytes = glb_bytes(&scene).unwrap();
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(bytes.len() % 4, 0);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );
    let gltf = gltf::Gltf::from_slice(&bytes).expect("valid glb");
    let blob = gltf.blob.clone().expect("BIN chunk");

    let root = gltf.default_scene().expect("default scene");
    let roots: Vec<_> = root.nodes().collect();
    assert_eq!(roots.len(), 1);
    assert_eq!(roots[0].name(), Some("object_frame"));
    let children: Vec<_> = roots[0].children().collect();
    // object, hand, two contact spheres, two normal arrows.
    assert_eq!(children.len(), 6);
    assert_eq!(gltf.nodes().count(), 7);

    for (node, part) in children.iter().zip(&scene.parts) {
        assert_eq!(node.name(), Some(part.name.as_str()));
        let (t, r, s) = node.transform().decomposed();
        let pt = part.pose.translation.vector;
        let pq = part.pose.rotation.coords;
        for k in 0..3 {
            assert!((f64::from(t[k]) - pt[k]).abs() < 1e-6);
            assert!((s[k] - 1.0).abs() < 1e-6);
        }
        // q and −q are the same rotation.
        let dot: f64 = (0..4).map(|k| f64::from(r[k]) * pq[k]).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-6);

        let mesh = node.mesh().expect("part has a mesh");
        let prim = mesh.primitives().next().unwrap();
        let reader = prim.reader(|_| Some(&blob[..]));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let normals: Vec<[f32; 3]> = reader.read_normals().unwrap().collect();
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(positions.len(), part.mesh.positions.len());
        assert_eq!(normals.len(), part.mesh.positions.len());
        assert_eq!(indices.len(), 3 * part.mesh.triangles.len());
        for (a, b) in positions.iter().zip(&part.mesh.positions) {
            for k in 0..3 {
                assert!((f64::from(a[k]) - b[k]).abs() < 1e-6);
            }
        }
        for (a, b) in indices.chunks(3).zip(&part.mesh.triangles) {
            assert_eq!(a, b);
        }
        // Accessor bounds are the exact extremes of the stored f32 positions.
        let acc = prim.get(&gltf::Semantic::Positions).unwrap();
        let min: Vec<f32> = serde_json::from_value(acc.min().unwrap()).unwrap();
        let max: Vec<f32> = serde_json::from_value(acc.max().unwrap()).unwrap();
        for k in 0..3 {
            let lo = positions.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min);
            let hi = positions
                .iter()
                .map(|p| p[k])
                .fold(f32::NEG_INFINITY, f32::max);
            assert_eq!(min[k], lo);
            assert_eq!(max[k], hi);
        }
        let colour = prim.material().pbr_metallic_roughness().base_color_factor();
        assert_eq!(colour, part.color);
        // Every buffer view starts on a 4-byte boundary.
        for view in gltf.views() {
            assert_eq!(view.offset() % 4, 0);
        }
    }
    // The object frame's +z is glTF's +y.
    let r = roots[0].transform().decomposed().1;
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        f64::from(r[3]),
        f64::from(r[0]),
        f64::from(r[1]),
        f64::from(r[2]),
    ));
    assert!((q * Vector3::z() - Vector3::y()).norm() < 1e-6);
}

#[test]
fn glb_rejects_broken_parts_and_empty_scenes_with_the_part_named() {
    assert!(matches!(glb_bytes(&Scene::new()), Err(SceneError::Empty)));
    let mut scene = Scene::new();
    let mut mesh = uv_sphere(1.0, 6, 3);
    mesh.triangles.push([0, 1, 999]);
    scene.add("broken", mesh, palette::OBJECT, Isometry3::identity());
    let err = glb_bytes(&scene).unwrap_err().to_string();
    assert!(err.contains("broken") && err.contains("999"), "{err}");

    let mut scene = Scene::new();
    let mut mesh = uv_sphere(1.0, 6, 3);
    mesh.positions[2].x = f64::NAN;
    scene.add("nan", mesh, palette::OBJECT, Isometry3::identity());
    assert!(glb_bytes(&scene).unwrap_err().to_string().contains("nan"));
}

#[test]
fn a_part_without_triangles_becomes_a_node_without_a_mesh() {
    let mut scene = test_scene();
    scene.add(
        "nothing",
        SurfaceMesh::default(),
        palette::HAND,
        Isometry3::identity(),
    );
    let bytes = glb_bytes(&scene).unwrap();
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let node = gltf.nodes().find(|n| n.name() == Some("nothing")).unwrap();
    assert!(node.mesh().is_none());
    assert_eq!(gltf.meshes().count(), 6);
}
