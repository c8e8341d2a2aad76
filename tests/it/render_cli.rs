//! `graspdb render` and `graspdb export` end to end: a known scene checked against the
//! camera model, re-read exports, and clear errors for bad options.

use crate::common::cli::{glb_node_names, graspdb, ok, write_off};
use graspdb_fixtures::analytic_meshes::fan_capped_cylinder;
use graspdb_test_records as test_records;

use graspdb_builder::scene::primitives::uv_sphere;
use graspdb_schema::hand::Link;
use graspdb_schema::store_records::GraspSet;
use graspdb_schema::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Runs `graspdb ARGS FLAG INPUT --out OUT` (FLAG `--mesh` or `--store`) and asserts that it
/// succeeded; returns what it printed on stderr.
fn written(args: &[&str], flag: &str, input: &Path, out: &Path) -> String {
    let o = graspdb()
        .args(args)
        .arg(flag)
        .arg(input)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    String::from_utf8_lossy(&ok(&o).stderr).into_owned()
}

/// A UV sphere of radius `r` at `c` as an OFF file. With 64 segments and 48 rings its
/// bounding box is exactly the sphere's (vertices at the poles, the equator and ±x, ±y).
fn sphere_off(dir: &Path, r: f64, c: [f64; 3]) -> PathBuf {
    let mut m = uv_sphere(r, 64, 48);
    for p in &mut m.positions {
        *p += nalgebra::Vector3::from(c);
    }
    let path = dir.join("ball.off");
    write_off(&path, &m);
    path
}

fn read_png(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let px = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

#[test]
fn rendered_sphere_lands_where_the_camera_model_puts_it() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = sphere_off(dir.path(), 0.05, [0.3, -0.2, 0.1]);
    let png = dir.path().join("ball.png");
    let args = [
        "render",
        "--view",
        "front",
        "--orthographic",
        "--size",
        "300x200",
    ];
    written(
        &[&args[..], &["--supersample", "1", "--mesh-only"]].concat(),
        "--mesh",
        &mesh,
        &png,
    );
    let (w, h, px) = read_png(&png);
    assert_eq!((w, h), (300, 200));
    // The fitted orthographic camera spans ±(R/0.9) vertically, R the bounding sphere of the
    // box, R = r√3; so the ball is a disc of radius 0.9/√3 · h/2 px at the picture centre.
    let radius_px = 0.9 / 3f64.sqrt() * f64::from(h) / 2.0;
    let expect_area = PI * radius_px * radius_px;
    let (mut n, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (i, p) in px.iter().enumerate() {
        // Background is white; the caption (object name) is dark grey ink, not the object.
        if *p != [255, 255, 255] && *p != [30, 30, 30] {
            n += 1.0;
            sx += (i as u32 % w) as f64 + 0.5;
            sy += (i as u32 / w) as f64 + 0.5;
        }
    }
    assert!(n > 0.0, "picture is blank");
    assert!(
        (n - expect_area).abs() < 0.03 * expect_area,
        "{n} vs {expect_area}"
    );
    assert!((sx / n - 150.0).abs() < 1.0 && (sy / n - 100.0).abs() < 1.0);
}

#[test]
fn exported_glb_and_ply_of_a_mesh_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = sphere_off(dir.path(), 0.05, [0.0; 3]);
    let glb = dir.path().join("ball.glb");
    written(
        &["export", "--mesh-only", "--longest-side", "0.3"],
        "--mesh",
        &mesh,
        &glb,
    );
    let bytes = std::fs::read(&glb).unwrap();
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let names: Vec<_> = gltf
        .nodes()
        .map(|n| n.name().unwrap().to_string())
        .collect();
    assert_eq!(names, vec!["ball", "object_frame"]);
    let prim = gltf.meshes().next().unwrap().primitives().next().unwrap();
    let acc = prim.get(&gltf::Semantic::Positions).unwrap();
    assert_eq!(acc.count(), 64 * 47 + 2);
    // --longest-side 0.3 scaled the 0.1 m ball threefold.
    let max: Vec<f32> = serde_json::from_value(acc.max().unwrap()).unwrap();
    assert!((max[2] - 0.15).abs() < 1e-6, "{max:?}");

    let ply = dir.path().join("ball.ply");
    written(&["export", "--mesh-only"], "--mesh", &mesh, &ply);
    let bytes = std::fs::read(&ply).unwrap();
    let header = String::from_utf8_lossy(&bytes[..400]);
    assert!(header.contains(&format!("element vertex {}", 64 * 47 + 2)));
    assert!(header.contains(&format!("element face {}", 2 * 64 * 47)));
    assert!(header.contains("property uchar red"));
}

fn test_hand() -> HandModel {
    HandModel {
        description: "one-link test hand".into(),
        links: vec![Link {
            name: "palm".into(),
            // A flat paddle 8 cm above the object's centre.
            bodies: vec![hand::Superellipsoid {
                semi_axes: [0.04, 0.03, 0.01],
                exponents: [0.3, 0.3],
                pose: Pose {
                    translation: [0.0, 0.0, 0.08],
                    rotation: [0.0, 0.0, 0.0, 1.0],
                },
            }],
        }],
        ..test_records::palm_hand("paddle", &["flat"])
    }
}

/// A store holding a ball and three grasps, each with a contact on the ball.
fn ball_store(dir: &Path) -> PathBuf {
    let store = dir.join("store");
    let m = uv_sphere(0.05, 32, 16);
    let mesh = StoredMesh {
        positions: m.positions.iter().map(|p| [p.x, p.y, p.z]).collect(),
        triangles: m.triangles.clone(),
        normals: m.normals.iter().map(|n| [n.x, n.y, n.z]).collect(),
    };
    let record = ObjectRecord {
        file: "ball.off".into(),
        vertex_count: m.positions.len() as u32,
        face_count: m.triangles.len() as u32,
        area: m.area(),
        volume: m.signed_volume(),
        input_hash: 2,
        ..test_records::object_record("ball")
    };
    let grasps = (0..3)
        .map(|i| {
            let a = i as f64;
            // No bodies: the CLI poses the hand by forward kinematics.
            Grasp {
                placement_rank: i,
                sample: i,
                contacts: vec![test_records::contact(
                    [0.05 * a.cos(), 0.0, 0.05 * a.sin()],
                    [a.cos(), 0.0, a.sin()],
                    0,
                )],
                ..test_records::grasp("flat", true, 0.05 - 0.01 * a, 0.1 * a)
            }
        })
        .collect();
    let set = GraspSet {
        input_hash: 3,
        ..test_records::grasp_set("ball", "paddle", "flat", grasps)
    };
    let w = graspdb_store::StoreWriter::begin(&store).unwrap();
    w.put_hand(&test_hand()).unwrap();
    w.put_object(&record, &mesh, &[]).unwrap();
    w.put_results(&set, &[]).unwrap();
    w.commit(&BuildMetadata {
        units_built: 1,
        ..test_records::metadata(&[("paddle", &["flat"])])
    })
    .unwrap();
    store
}

#[test]
fn top_n_from_a_store_renders_a_grid_with_contacts_and_exports_every_grasp() {
    let dir = tempfile::tempdir().unwrap();
    let store = ball_store(dir.path());
    let png = dir.path().join("top.png");
    written(
        &[
            "render", "--object", "ball", "--top", "3", "--view", "front",
        ],
        "--store",
        &store,
        &png,
    );
    let (w, h, px) = read_png(&png);
    // Default grid: 2 columns × 2 rows of 320 × 340.
    assert_eq!((w, h), (640, 680));
    let yellow = |p: &[u8; 3]| p[0] > 120 && p[1] > 100 && p[2] < 60;
    // The hand's orange: red well above green, green well above blue.
    let orange = |p: &[u8; 3]| {
        let [r, g, b] = p.map(i32::from);
        r > 60 && r > g + 25 && g > b + 10 && r < 2 * g + 60
    };
    for tile in 0..4u32 {
        let (x0, y0) = ((tile % 2) * 320, (tile / 2) * 340);
        let n = (y0..y0 + 340)
            .flat_map(|y| (x0..x0 + 320).map(move |x| (x, y)))
            .filter(|&(x, y)| yellow(&px[(y * w + x) as usize]))
            .count();
        let hand = (y0..y0 + 340)
            .flat_map(|y| (x0..x0 + 320).map(move |x| (x, y)))
            .filter(|&(x, y)| orange(&px[(y * w + x) as usize]))
            .count();
        if tile < 3 {
            assert!(n > 10, "tile {tile} shows its contact: {n} yellow pixels");
            assert!(
                hand > 500,
                "tile {tile} shows the hand: {hand} orange pixels"
            );
        } else {
            assert_eq!(n, 0, "the fourth tile is empty");
        }
    }

    let glb = dir.path().join("top.glb");
    written(
        &["export", "--object", "ball", "--top", "3"],
        "--store",
        &store,
        &glb,
    );
    let names = glb_node_names(&glb);
    for r in 0..3 {
        assert!(names.contains(&format!("rank_{r}/contact_0")), "{names:?}");
        assert!(names.contains(&format!("rank_{r}/normal_0")), "{names:?}");
    }
    assert!(names.contains(&"ball".to_string()));
    assert!(names.contains(&"rank_0/hand".to_string()), "{names:?}");
}

#[test]
fn bad_options_fail_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = sphere_off(dir.path(), 0.05, [0.0; 3]);
    let run = |args: &[&str]| {
        let out = graspdb()
            .args(args)
            .arg("--mesh")
            .arg(&mesh)
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} should fail");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let png = dir.path().join("x.png");
    let png = png.to_str().unwrap();
    assert!(run(&["render", "--size", "0x10", "--out", png]).contains("positive"));
    assert!(run(&["render", "--size", "big", "--out", png]).contains("WxH"));
    assert!(run(&["render", "--view", "under", "--out", png]).contains("iso, front, side or top"));
    assert!(run(&["render", "--out", "x.jpg"]).contains(".png"));
    assert!(run(&["export", "--out", "x.obj"]).contains(".glb or .ply"));
    let out = graspdb()
        .args(["render", "--mesh", "/nonexistent/mesh.off", "--out", png])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("mesh.off"));
}

/// A closed, outward cylinder of radius 3 cm and height 16 cm about z as OFF: the object
/// `stability_plan` shows to have stable SAH grasps with `paper_closed`.
fn can_off(dir: &Path) -> PathBuf {
    let path = dir.join("can.off");
    write_off(&path, &fan_capped_cylinder(0.03, 0.16, 72, 48));
    path
}

#[test]
fn render_mesh_runs_the_pipeline_and_draws_the_hand() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = can_off(dir.path());
    let png = dir.path().join("can.png");
    let err = written(
        &["render", "--samples", "150", "--size", "240x200"],
        "--mesh",
        &mesh,
        &png,
    );
    // The default preshape, and what was computed.
    assert!(err.contains("paper_closed:"), "{err}");
    assert!(
        err.contains("placements") && err.contains("stable"),
        "{err}"
    );
    let (w, h, px) = read_png(&png);
    assert_eq!((w, h), (240, 200));
    let background = px.iter().filter(|p| **p == [255, 255, 255]).count();
    assert!(
        background < px.len() * 95 / 100,
        "picture is (nearly) blank"
    );
    let orange = |p: &[u8; 3]| {
        let [r, g, b] = p.map(i32::from);
        r > 60 && r > g + 25 && g > b + 10 && r < 2 * g + 60
    };
    let hand = px.iter().filter(|p| orange(p)).count();
    assert!(hand > 300, "the hand is drawn: {hand} orange pixels");
    // The object's light blue-grey (0.62, 0.70, 0.80): blue above green above red.
    let object = px
        .iter()
        .filter(|p| p[2] > p[1] && p[1] > p[0] && p[2] > 60 && p[2] - p[0] > 15)
        .count();
    assert!(
        object > 100,
        "the object is drawn: {object} blue-grey pixels"
    );
    // Without --top only the default preshape is planned.
    assert!(!err.contains("cylindrical:"), "{err}");

    // --placements: matching only, no final configuration; a grid with --top.
    let err = written(
        &["render", "--samples", "150", "--placements", "--top", "2"],
        "--mesh",
        &mesh,
        &png,
    );
    assert!(err.contains("showing them by Ds"), "{err}");
    assert!(!err.contains("finished"), "no final configuration: {err}");
    let (w, h, px) = read_png(&png);
    // Two tiles of the default 320 × 340 side by side.
    assert_eq!((w, h), (640, 340));
    assert!(px.iter().filter(|p| orange(p)).count() > 300, "hands drawn");
}

#[test]
fn placements_from_a_store_show_no_final_grasps() {
    // The ball store has three grasps and no stored placements: --placements must not fall
    // back to the grasps (their contacts), and must say what it showed.
    let dir = tempfile::tempdir().unwrap();
    let store = ball_store(dir.path());
    let glb = dir.path().join("pl.glb");
    let err = written(
        &["export", "--object", "ball", "--placements", "--top", "3"],
        "--store",
        &store,
        &glb,
    );
    let names = glb_node_names(&glb);
    assert_eq!(names, vec!["ball", "object_frame"]);
    assert!(err.contains("(0 grasps or placements shown"), "{err}");
}
