//! `graspdb export --mesh` end to end: the whole pipeline runs on a generated cylinder with
//! the SAH, and the glb holds the object, one hand per rank and the contacts on the object's
//! surface; the PLY of the same selection carries the same parts (by colour); a broken mesh
//! file fails with a message naming it.

use crate::common::cli::{assert_truncated_mesh_refused, glb_node_names, graspdb, write_off};
use graspdb_fixtures::analytic_meshes::fan_capped_cylinder;
use std::path::{Path, PathBuf};

const R: f64 = 0.03;
const H: f64 = 0.16;

/// A closed, outward cylinder of radius `R` and height `H` about z, base at z = 0, as OFF
/// (the object `stability_plan` shows to have stable SAH grasps with `paper_closed`).
fn cylinder_off(dir: &Path) -> PathBuf {
    let path = dir.join("can.off");
    write_off(&path, &fan_capped_cylinder(R, H, 72, 48));
    path
}

fn run_ok(args: &[&str], mesh: &Path, out: &Path) -> String {
    let o = graspdb()
        .args(args)
        .arg("--mesh")
        .arg(mesh)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    err
}

/// Number of `[[links.bodies]]` tables in the SAH hand file: one superellipsoid each.
fn sah_bodies() -> usize {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/data/hands/sah.toml"))
        .unwrap();
    text.lines()
        .filter(|l| l.trim_start().starts_with("[[links.bodies]]"))
        .count()
}

/// Vertices of one hand body as `hand_body_mesh` meshes it: a 24 × 16 UV grid with one
/// vertex per pole.
const BODY_VERTICES: usize = 24 * 15 + 2;

#[test]
fn export_mesh_runs_the_pipeline_and_writes_object_hands_and_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = cylinder_off(dir.path());
    // --top without --preshape: every SAH preshape is planned.
    let args = ["export", "--samples", "150", "--top", "3"];
    let glb = dir.path().join("can.glb");
    let err = run_ok(&args, &mesh, &glb);
    for p in ["paper_closed", "paper_open", "cylindrical", "wide_open"] {
        assert!(err.contains(&format!("  {p}: ")), "{p} planned: {err}");
    }
    // The summary line "can: P placements, G grasps (S stable) over 4 preshape(s); …".
    let summary = err
        .lines()
        .find(|l| l.starts_with("can: ") && l.contains(" grasps ("))
        .unwrap_or_else(|| panic!("no summary line: {err}"));
    let grasps: usize = summary
        .split(", ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{summary}"));
    assert!(grasps >= 1, "the SAH grasps a 6 cm can: {err}");
    let shown = grasps.min(3);

    let names = glb_node_names(&glb);
    assert!(names.contains(&"can".to_string()), "{names:?}");
    assert!(names.contains(&"object_frame".to_string()), "{names:?}");
    let hands: Vec<&String> = names.iter().filter(|n| n.ends_with("/hand")).collect();
    assert_eq!(hands.len(), shown, "a hand per rank: {names:?}");
    for r in 0..shown {
        assert!(names.contains(&format!("rank_{r}/hand")), "{names:?}");
        assert!(names.contains(&format!("rank_{r}/contact_0")), "{names:?}");
        assert!(names.contains(&format!("rank_{r}/normal_0")), "{names:?}");
    }
    let gltf = gltf::Gltf::from_slice(&std::fs::read(&glb).unwrap()).unwrap();
    let mut part_vertices: Vec<(String, usize)> = Vec::new();
    for node in gltf.nodes() {
        let name = node.name().unwrap().to_string();
        let Some(m) = node.mesh() else { continue };
        let prim = m.primitives().next().unwrap();
        let count = prim.get(&gltf::Semantic::Positions).unwrap().count();
        if name.ends_with("/hand") {
            assert_eq!(count, sah_bodies() * BODY_VERTICES, "{name}");
            // The hand root is near the object, not somewhere off in space.
            let (t, _, _) = node.transform().decomposed();
            let radial = (t[0] * t[0] + t[1] * t[1]).sqrt();
            assert!(
                radial < 0.25 && t[2] > -0.2 && t[2] < H as f32 + 0.2,
                "{name}: {t:?}"
            );
        }
        if name.contains("/contact_") {
            // Each contact sphere sits at its contact, on the cylinder's surface.
            let (t, _, _) = node.transform().decomposed();
            let radial = f64::from((t[0] * t[0] + t[1] * t[1]).sqrt());
            let z = f64::from(t[2]);
            let on_side = (radial - R).abs() < 2e-3 && (-1e-3..=H + 1e-3).contains(&z);
            let on_cap = radial <= R + 1e-3 && (z.abs() < 2e-3 || (z - H).abs() < 2e-3);
            assert!(on_side || on_cap, "{name} at r {radial}, z {z}");
        }
        if name == "can" {
            assert_eq!(count, 72 * 49 + 2);
        }
        part_vertices.push((name, count));
    }

    // The PLY of the same selection: the same parts, one after the other, recognised by
    // their colours.
    let ply = dir.path().join("can.ply");
    run_ok(&args, &mesh, &ply);
    let bytes = std::fs::read(&ply).unwrap();
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let header = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let total: usize = part_vertices.iter().map(|(_, n)| n).sum();
    assert!(
        header.contains(&format!("element vertex {total}\n")),
        "{header}"
    );
    // x y z nx ny nz as f32, then red green blue alpha as u8.
    let stride = 6 * 4 + 4;
    let colour = |i: usize| {
        let o = end + i * stride + 24;
        [bytes[o], bytes[o + 1], bytes[o + 2]]
    };
    let rgb = |c: [f32; 3]| c.map(|v| (v * 255.0).round() as u8);
    let mut start = 0;
    for (name, n) in &part_vertices {
        let want = if name.ends_with("/hand") {
            rgb([0.90, 0.45, 0.15])
        } else if name.contains("/contact_") {
            rgb([1.0, 0.88, 0.0])
        } else if name.contains("/normal_") {
            rgb([0.10, 0.75, 0.20])
        } else {
            rgb([0.62, 0.70, 0.80])
        };
        assert_eq!(colour(start), want, "first vertex of {name}");
        assert_eq!(colour(start + n - 1), want, "last vertex of {name}");
        start += n;
    }
    assert_eq!(start, total);
}

#[test]
fn export_of_a_broken_mesh_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let glb = dir.path().join("x.glb");
    let args = ["export", "--samples", "10", "--out", glb.to_str().unwrap()];
    assert_truncated_mesh_refused(dir.path(), "broken_cup.off", &args);
    assert!(!glb.exists());
}
