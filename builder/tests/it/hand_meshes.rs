//! For every preshape of both hands: the hand mesh is closed, 2-manifold, one component and
//! outward; its volume matches a Monte-Carlo estimate of the union of the superellipsoids; its
//! extent matches the union's; the contact-zone centre is on the palmar side of the anchor.

use graspdb_builder::hand::superellipsoid::PosedSuperellipsoid;
use graspdb_builder::hand::{contact_zone, hand_mesh, HandKinematics, DEFAULT_SPACING};
use graspdb_builder::rng::SplitMix64;
use graspdb_schema::HandModel;
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;

fn load(name: &str) -> HandKinematics {
    let path = format!("{}/../data/hands/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    HandKinematics::new(&HandModel::from_toml_str(&text, &path).unwrap()).unwrap()
}

/// Surface points of a superellipsoid from its parametric form
/// (x = a1 c(η)^ε1 c(ω)^ε2, y = a2 c(η)^ε1 s(ω)^ε2, z = a3 s(η)^ε1, signed powers).
fn surface_points(b: &graspdb_builder::hand::PosedBody, n: usize) -> Vec<Point3<f64>> {
    let sp = |v: f64, e: f64| v.signum() * v.abs().powf(e);
    let [a1, a2, a3] = b.shape.semi_axes;
    let [e1, e2] = b.shape.exponents;
    let mut out = Vec::new();
    for i in 0..=n {
        let eta = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / n as f64;
        for j in 0..2 * n {
            let om = std::f64::consts::PI * j as f64 / n as f64;
            let p = Point3::new(
                a1 * sp(eta.cos(), e1) * sp(om.cos(), e2),
                a2 * sp(eta.cos(), e1) * sp(om.sin(), e2),
                a3 * sp(eta.sin(), e1),
            );
            out.push(b.pose * p);
        }
    }
    out
}

/// Closed and oriented (every directed edge once, with its reverse once) and
/// vertex-manifold (the faces around each vertex form one fan).
fn assert_closed_manifold(tag: &str, vertices: usize, triangles: &[[u32; 3]]) {
    // Closed and oriented: every directed edge once, with its reverse once.
    let mut directed: HashMap<(u32, u32), u32> = HashMap::new();
    for t in triangles {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{tag}: degenerate face"
        );
        for e in 0..3 {
            *directed.entry((t[e], t[(e + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &directed {
        assert_eq!(c, 1, "{tag}: directed edge ({a},{b}) used {c} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "{tag}: boundary edge ({a},{b})"
        );
    }
    // Vertex-manifold: the faces around each vertex form one fan (a single cycle).
    let mut fan: Vec<HashMap<u32, u32>> = vec![HashMap::new(); vertices];
    for t in triangles {
        for e in 0..3 {
            fan[t[e] as usize].insert(t[(e + 1) % 3], t[(e + 2) % 3]);
        }
    }
    for (v, f) in fan.iter().enumerate() {
        assert!(f.len() >= 3, "{tag}: vertex {v} in {} faces", f.len());
        let start = *f.keys().next().unwrap();
        let (mut cur, mut steps) = (start, 0);
        loop {
            cur = f[&cur];
            steps += 1;
            if cur == start {
                break;
            }
            assert!(steps <= f.len(), "{tag}: vertex {v} is not a single fan");
        }
        assert_eq!(steps, f.len(), "{tag}: vertex {v} joins several fans");
    }
}

/// The triangles with every vertex replaced by the first vertex at the same f32 position (the
/// precision of glTF and binary PLY exports).
fn weld_by_position(positions: &[Point3<f64>], triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut first: HashMap<[u32; 3], u32> = HashMap::new();
    let remap: Vec<u32> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let key = [p.x as f32, p.y as f32, p.z as f32].map(f32::to_bits);
            *first.entry(key).or_insert(i as u32)
        })
        .collect();
    triangles
        .iter()
        .map(|t| t.map(|v| remap[v as usize]))
        .collect()
}

/// No face has an area below 1e-6 of a grid cell's face (h²).
fn assert_no_zero_area_face(tag: &str, positions: &[Point3<f64>], triangles: &[[u32; 3]], h: f64) {
    for (i, t) in triangles.iter().enumerate() {
        let [a, b, c] = t.map(|v| positions[v as usize]);
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        assert!(area > 1e-6 * h * h, "{tag}: face {i} has area {area:e} m²");
    }
}

/// `gaps`: the hand's links may leave gaps between them (an imported hand keeps its
/// description's collision geometry, whose links need not touch: joint clearances), so the
/// mesh may have dropped components; the kept mesh must still be closed and manifold, and the
/// volume and extent checks, which assume every body meshed, are then skipped.
fn check_hand(file: &str) {
    check_hand_with(file, false)
}

fn check_hand_with(file: &str, gaps: bool) {
    let kin = load(file);
    let h = DEFAULT_SPACING;
    for preshape in kin.model().preshapes.iter().map(|p| p.name.clone()) {
        let q = kin.preshape(&preshape).unwrap();
        let hm = hand_mesh(&kin, &q, h).unwrap();
        let m = &hm.mesh;
        let tag = format!("{file} {preshape}");

        assert_closed_manifold(&tag, m.positions.len(), &m.triangles);
        let welded = weld_by_position(&m.positions, &m.triangles);
        assert_closed_manifold(
            &format!("{tag} (welded by f32 position)"),
            m.positions.len(),
            &welded,
        );
        assert_no_zero_area_face(&tag, &m.positions, &m.triangles, h);
        // One component (and nothing was dropped).
        if gaps && hm.dropped_components > 0 {
            println!(
                "{tag}: {} components apart from the largest dropped (links that do not touch)",
                hm.dropped_components
            );
        } else {
            assert_eq!(hm.dropped_components, 0, "{tag}: bodies are not connected");
        }
        let mut comp: Vec<usize> = (0..m.positions.len()).collect();
        fn find(c: &mut [usize], mut x: usize) -> usize {
            while c[x] != x {
                c[x] = c[c[x]];
                x = c[x];
            }
            x
        }
        for t in &m.triangles {
            for e in 1..3 {
                let (a, b) = (
                    find(&mut comp, t[0] as usize),
                    find(&mut comp, t[e] as usize),
                );
                comp[a] = b;
            }
        }
        let root = find(&mut comp, 0);
        assert!(
            (0..m.positions.len()).all(|v| find(&mut comp, v) == root),
            "{tag}: components"
        );

        let bodies = kin.bodies(&q);
        if hm.dropped_components == 0 {
            // Volume against a seeded Monte-Carlo estimate of the union of the bodies.
            let posed: Vec<PosedSuperellipsoid> = bodies
                .iter()
                .map(|b| PosedSuperellipsoid::new(&b.shape, &b.pose))
                .collect();
            let boxes: Vec<_> = posed.iter().map(|p| p.aabb()).collect();
            let (lo, hi) = boxes
                .iter()
                .copied()
                .reduce(|(a, b), (c, d)| (a.inf(&c), b.sup(&d)))
                .unwrap();
            // Seeded, so the Monte-Carlo estimate is reproducible.
            let mut rng = SplitMix64::new(0x5EED ^ file.len() as u64);
            let n = 400_000;
            let mut hits = 0usize;
            for _ in 0..n {
                let p = rng.in_box(&lo, &hi);
                let inside = posed.iter().zip(&boxes).any(|(b, (bl, bh))| {
                    p.x >= bl.x
                        && p.y >= bl.y
                        && p.z >= bl.z
                        && p.x <= bh.x
                        && p.y <= bh.y
                        && p.z <= bh.z
                        && b.contains(&p)
                });
                hits += inside as usize;
            }
            let box_volume = (hi - lo).iter().product::<f64>();
            let mc = box_volume * hits as f64 / n as f64;
            let vol = m.signed_volume();
            assert!(vol > 0.0, "{tag}: not outward ({vol})");
            let rel = (vol - mc).abs() / mc;
            println!(
                "{tag}: mesh volume {vol:.4e} m³, Monte Carlo {mc:.4e} m³ ({:.2}%)",
                rel * 100.0
            );
            assert!(rel < 0.03, "{tag}: volume {vol} vs Monte Carlo {mc}");

            // Extent: the mesh's bounding box against the union's (dense surface samples).
            let mut ulo = Point3::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
            let mut uhi = -ulo;
            for b in &bodies {
                for p in surface_points(b, 120) {
                    ulo = ulo.inf(&p);
                    uhi = uhi.sup(&p);
                }
            }
            let (mlo, mhi) = m.bounding_box().unwrap();
            for d in 0..3 {
                assert!(
                    (mlo[d] - ulo[d]).abs() < 2.0 * h,
                    "{tag}: min[{d}] {} vs {}",
                    mlo[d],
                    ulo[d]
                );
                assert!(
                    (mhi[d] - uhi[d]).abs() < 2.0 * h,
                    "{tag}: max[{d}] {} vs {}",
                    mhi[d],
                    uhi[d]
                );
            }
        }

        // Contact-zone centre: palmar of the anchor, facing the palmar direction, near it.
        let (anchor, palmar) = contact_zone::anchor(&kin, &q);
        let c = m.positions[hm.contact_vertex as usize];
        // An imported hand's anchor is a point of its palm surface (the overlay's), not a
        // point inside a phalanx, so only the files made for this project are held to it.
        assert!(
            gaps || (c - anchor).dot(&palmar) > 0.0,
            "{tag}: contact centre {c} not palmar of the anchor {anchor} ({palmar:?})"
        );
        assert!(
            hm.contact_normal.dot(&palmar) >= 0.7,
            "{tag}: contact normal"
        );
        assert!((hm.contact_normal.norm() - 1.0).abs() < 1e-9);
        assert!(
            (c - anchor).norm() < 0.03,
            "{tag}: contact centre far from the anchor"
        );
        for (p, nrm) in m.positions.iter().zip(&m.normals) {
            assert!(p.coords.iter().all(|v| v.is_finite()));
            assert!((nrm.norm() - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn sah_preshape_meshes_are_closed_manifold_and_match_the_bodies() {
    check_hand("sah.toml");
}

#[test]
fn barrett_preshape_meshes_are_closed_manifold_and_match_the_bodies() {
    check_hand("barrett_bh8.toml");
}

/// The imported hands (`graspdb hand-import`, shipped in data/hands): every preshape meshes
/// closed, connected and matching its bodies.
#[test]
fn imported_barrett_preshape_meshes_are_closed_manifold_and_match_the_bodies() {
    check_hand_with("barrett_bh8_urdf.toml", true);
}

#[test]
fn imported_allegro_preshape_meshes_are_closed_manifold_and_match_the_bodies() {
    check_hand_with("allegro.toml", true);
}

#[test]
fn imported_shadow_preshape_meshes_are_closed_manifold_and_match_the_bodies() {
    check_hand_with("shadow.toml", true);
}

#[test]
fn imported_franka_preshape_meshes_are_closed_manifold_and_match_the_bodies() {
    check_hand_with("franka_hand.toml", true);
}

/// Regression: with interpolation clamped 1e-6 from the grid samples, this mesh had 538
/// zero-area faces and 376 vertex pairs from different grid edges at one position, so after
/// welding by position edges were shared by 4 to 10 faces.
#[test]
fn sah_paper_closed_mesh_welded_by_position_is_manifold_without_zero_area_faces() {
    let kin = load("sah.toml");
    let q = kin.preshape("paper_closed").unwrap();
    let m = hand_mesh(&kin, &q, DEFAULT_SPACING).unwrap().mesh;
    assert_no_zero_area_face("paper_closed", &m.positions, &m.triangles, DEFAULT_SPACING);
    let welded = weld_by_position(&m.positions, &m.triangles);
    assert_eq!(welded, m.triangles, "vertices coincide at f32 precision");
    assert_closed_manifold("paper_closed welded", m.positions.len(), &welded);
}

#[test]
fn sah_contact_centre_is_on_the_middle_phalanx_palmar_face() {
    let kin = load("sah.toml");
    let q = kin.preshape("paper_open").unwrap();
    let hm = hand_mesh(&kin, &q, DEFAULT_SPACING).unwrap();
    let link = kin.link_index("middle_middle").unwrap();
    let pose = kin.link_poses(&q)[link];
    // In the phalanx frame, the palmar face of its body is at z = 0.002 − 0.014 = −0.012.
    let local = pose.inverse() * hm.mesh.positions[hm.contact_vertex as usize];
    assert!((local.z + 0.012).abs() < 2.0 * DEFAULT_SPACING, "{local}");
    assert!(
        local.x.abs() < 0.01 && local.y > -0.011 && local.y < 0.041,
        "{local}"
    );
    let n_local = pose.inverse_transform_vector(&hm.contact_normal);
    assert!(
        n_local.dot(&Vector3::new(0.0, 0.0, -1.0)) > 0.9,
        "{n_local}"
    );
}
