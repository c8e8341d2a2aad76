//! A parallel-jaw grasp of a cylinder, worked out by hand and reproduced by the pipeline's
//! final configuration with the imported Franka hand (two prismatic fingers).
//!
//! Set-up (hand frame, from `hand.xml`): each finger frame sits at z = 0.0584 and slides along
//! its +y by q ∈ [0, 0.04]; the right finger is the left one turned by π about z, and
//! `finger_joint1` follows `finger_joint2`. The innermost collision boxes of a fingertip are
//! `fingertip_pad_collision_2` and `_3`: half-sizes 0.003 × 0.002 × 0.003 at (±0.0055, 0.002,
//! 0.05) in the finger frame, so their inner faces lie on the finger's y = 0 plane, i.e. the
//! hand's y = ±q, centred at z = 0.0584 + 0.05 = 0.1084 and spanning x ∈ ±[0.0025, 0.0085].
//! The cylinder (radius R = 15 mm, length 60 mm) lies along the hand's x axis with its axis
//! through that height. Closing from fully open, each jaw stops when those faces reach the
//! cylinder (the big pad, `_1`, is 1.5 mm further out, and the pads `_4`, `_5` sit 7 mm lower,
//! where the cylinder has receded by 1.7 mm: neither is within the 1 mm contact distance):
//!
//! - jaw opening 2q = 2R, the diameter (within the adjustment's contact tolerance);
//! - contacts on the two lines y = ±R, z = 0 of the cylinder, normals ±y: antipodal.
//!
//! ε, analytically. The contacts are p = (σa, sR, 0) for σ, s = ±1 (about the centroid
//! c = 0), inward unit normal −sŷ, friction μ = 0.5 and the 8-edge cone f = −sŷ + μ·e with e
//! at multiples of 45° in the xz plane starting on ±ẑ (`FrictionModel`'s tangent basis for
//! normals along y). A primitive wrench is w = (f, p × f / ρ), ρ = √(R² + (L/2)²) the
//! object's largest vertex distance from c. The Ferrari–Canny ε is the distance from the
//! origin to the nearest facet of the hull of the w: ε = min over unit u of h(u), with
//! h(u) = max_w w·u. Any force component in u meets a normal or a cone at full strength, so
//! the weakest directions are torques, u = (0; cx, cy, cz). With p × f = (y fz, −x fz,
//! x fy − y fx), at contact (σ, s) the best cone edge gives
//!
//!   ρ·h_σs = −cz·sσ·a + μ·S(−cz·s·R, cx·s·R − cy·σ·a),
//!
//! S the octagon's support function in the (x, z) tangent plane. The pure twist about the
//! grasp axis (cy = 1) gives μ·a/ρ, but it is not the minimum: tilting u towards z lets the
//! normal forces' torque about z (the −cz·sσ·a term) offset the friction needed about x.
//! While the second argument dominates (|first| ≤ tan(π/8)·|second|), S = |second| and the
//! largest of the four is μ·cy·a + |cz·a + μ·cx·R| (t = sσ = ±1 both occur); so
//! cz·a = −μ·cx·R, and cy is as small as the octagon allows: |cz|·R = tan(π/8)·(cy·a −
//! |cx|·R). With k = tan(π/8) = √2 − 1, ζ = |cz|/cy = k·a / (R + k·a/μ) and
//! ξ = |cx|/cy = ζ·a/(μ·R), the unit norm gives cy = (1 + ζ² + ξ²)^(−1/2) and
//!
//!   ε = μ·a·cy / ρ,
//!
//! 1.2 % below the pure twist for this grasp. The test computes this value, checks it against
//! an exact computation written here (every hyperplane through 6 of the 32 primitive wrenches
//! with all of them on one side, from first principles, no qhull: it finds no nearer facet),
//! and the pipeline's ε against both.

use graspdb_builder::collision::ObjectModel;
use graspdb_builder::hand::HandKinematics;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::hand::HandModel;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::Pose;
use nalgebra::{Isometry3, Point3, SMatrix, SVector, Vector3};
use std::path::Path;

const R: f64 = 0.015;
const LENGTH: f64 = 0.06;
/// Inner face of the innermost pads along the finger's slide axis: centre 0.002, half-size
/// 0.002 (hand.xml).
const PAD_FACE: f64 = 0.0;
/// Those pads' centre height in the hand frame (hand.xml).
const PAD_Z: f64 = 0.0584 + 0.05;
const SEGMENTS: usize = 64;

fn franka() -> HandKinematics {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/hands/franka_hand.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let model = HandModel::from_toml_str(&text, "franka_hand.toml").unwrap();
    HandKinematics::new(&model).unwrap()
}

/// The closed cylinder along x, centred at the origin. Made here (not by the project's
/// primitives): 64 segments, so vertex lines lie exactly on y = ±R, z = 0.
fn cylinder() -> SurfaceMesh {
    let rings = 30;
    let mut pos = Vec::new();
    let mut tris: Vec<[u32; 3]> = Vec::new();
    let at = |a: f64, r: f64, x: f64| Point3::new(x, r * a.sin(), -r * a.cos());
    for i in 0..=rings {
        let x = -LENGTH / 2.0 + LENGTH * i as f64 / rings as f64;
        for s in 0..SEGMENTS {
            pos.push(at(std::f64::consts::TAU * s as f64 / SEGMENTS as f64, R, x));
        }
    }
    let v = |i: usize, s: usize| (i * SEGMENTS + s % SEGMENTS) as u32;
    for i in 0..rings {
        for s in 0..SEGMENTS {
            tris.push([v(i, s), v(i + 1, s), v(i + 1, s + 1)]);
            tris.push([v(i, s), v(i + 1, s + 1), v(i, s + 1)]);
        }
    }
    // Caps: a centre vertex each.
    for (i, x) in [(0usize, -LENGTH / 2.0), (rings, LENGTH / 2.0)] {
        let c = pos.len() as u32;
        pos.push(Point3::new(x, 0.0, 0.0));
        for s in 0..SEGMENTS {
            if i == 0 {
                tris.push([c, v(i, s + 1), v(i, s)]);
            } else {
                tris.push([c, v(i, s), v(i, s + 1)]);
            }
        }
    }
    let m = SurfaceMesh::new(pos, tris);
    // Orientation: the winding above is outward (positive volume) — flip all if not.
    if m.signed_volume() < 0.0 {
        let t = m.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
        return SurfaceMesh::new(m.positions.clone(), t);
    }
    m
}

/// Primitive wrenches written from the formulas above: 8 edges per contact, torque about the
/// origin divided by ρ.
fn wrenches(contacts: &[(Point3<f64>, Vector3<f64>)], mu: f64, rho: f64) -> Vec<[f64; 6]> {
    let mut out = Vec::new();
    for (p, n) in contacts {
        let n_in = -n.normalize();
        // Two tangents: the z axis and n_in × z (the contacts' normals are along y).
        let t1 = Vector3::z();
        let t2 = n_in.cross(&t1).normalize();
        for k in 0..8 {
            let th = std::f64::consts::TAU * k as f64 / 8.0;
            let f = n_in + mu * (th.cos() * t1 + th.sin() * t2);
            let t = p.coords.cross(&f) / rho;
            out.push([f.x, f.y, f.z, t.x, t.y, t.z]);
        }
    }
    out
}

/// The exact ε of the hull of `w`: the smallest offset of a hyperplane u·x = d (|u| = 1,
/// d > 0) through 6 affinely independent points with every point on its inner side.
fn exact_epsilon(w: &[[f64; 6]]) -> f64 {
    let n = w.len();
    let mut best = f64::INFINITY;
    let mut idx = [0usize; 6];
    // Enumerate the 6-subsets in lexicographic order.
    fn next(idx: &mut [usize; 6], n: usize) -> bool {
        let mut i = 5;
        loop {
            if idx[i] < n - 6 + i {
                idx[i] += 1;
                for j in i + 1..6 {
                    idx[j] = idx[j - 1] + 1;
                }
                return true;
            }
            if i == 0 {
                return false;
            }
            i -= 1;
        }
    }
    for (i, v) in idx.iter_mut().enumerate() {
        *v = i;
    }
    loop {
        // v·x = 1 through the six points: M v = 1.
        let m = SMatrix::<f64, 6, 6>::from_fn(|r, c| w[idx[r]][c]);
        if let Some(inv) = m.try_inverse() {
            let v: SVector<f64, 6> = inv * SVector::<f64, 6>::repeat(1.0);
            let ok = w
                .iter()
                .all(|p| SVector::<f64, 6>::from_column_slice(p).dot(&v) <= 1.0 + 1e-9);
            if ok && v.iter().all(|x| x.is_finite()) {
                best = best.min(1.0 / v.norm());
            }
        }
        if !next(&mut idx, n) {
            break;
        }
    }
    best
}

#[test]
fn franka_jaw_grasps_a_cylinder_as_computed_by_hand() {
    let grasp = jaw_on_cylinder(0.0);
    assert_eq!(
        grasp.pose,
        Pose::from_isometry(&Isometry3::translation(0.0, 0.0, -PAD_Z)),
        "the palm was free and centred: kept"
    );
}

/// Placed 6 mm off the cylinder's axis along the jaw axis, the jaw used to stop when the near
/// pad touched, with every contact on one finger (ε = 0). The final configuration now slides
/// the palm until both pads touch (`adjustment::parallel_jaw`): the grasp is the centred one.
#[test]
fn franka_jaw_off_centre_slides_until_both_pads_touch() {
    let offset = 0.006;
    let grasp = jaw_on_cylinder(offset);
    let t = grasp.pose.translation;
    println!("palm slid from y = {offset} to y = {:.6} m", t[1]);
    // The contact values are bisected to finger_step × 0.02 m / 2⁶ ≈ 16 µm on each side.
    assert!(t[1].abs() < 5e-5, "palm at {t:?}, not centred");
    assert!(t[0].abs() < 1e-12 && (t[2] + PAD_Z).abs() < 1e-12, "{t:?}");
}

/// The Franka hand placed with its pads' centre `offset` along the jaw axis (hand y) from the
/// cylinder's centre, then the final configuration; every check of the hand computation above
/// on the grasp it returns.
fn jaw_on_cylinder(offset: f64) -> graspdb_schema::grasp::Grasp {
    let hand = franka();
    let mesh = cylinder();
    let mut params = BuildParameters::default();
    // Only the pads' touching lines are contacts: 1 mm, the hand-touch rule of design.md.
    params.stability.contact_distance = 0.001;
    params.stability.contacts_per_link = 2;
    let object = ObjectModel::new(&mesh, params.adjustment.surface_spacing).unwrap();
    let open = hand.preshape("open").unwrap();
    // Object ← hand: the pad centre (0, 0, PAD_Z) onto the cylinder's centre.
    let pose = Isometry3::translation(0.0, offset, -PAD_Z);
    let grasp = crate::toy::finish_placement(
        &hand,
        &object,
        ("open", &open),
        Pose::from_isometry(&pose),
        (Point3::new(0.0, 0.0, -R), -Vector3::z()),
        &params,
    )
    .expect("a grasp");

    // Jaw opening = diameter.
    let j1 = hand.joint_index("finger_joint1").unwrap();
    let j2 = hand.joint_index("finger_joint2").unwrap();
    let (q1, q2) = (grasp.joints[j1], grasp.joints[j2]);
    assert!((q1 - q2).abs() < 1e-12, "coupled jaws {q1} {q2}");
    let opening = 2.0 * (q2 + PAD_FACE);
    let tol = params.adjustment.penetration_tolerance;
    println!(
        "jaw opening {opening:.6} m for a diameter of {:.6} m",
        2.0 * R
    );
    assert!(
        (opening - 2.0 * R).abs() <= 2.0 * tol,
        "opening {opening} vs diameter {}",
        2.0 * R
    );

    // Contacts: on the lines y = ±R, z = 0, outward normals ±y, both jaws, symmetric in x.
    let cs = &grasp.contacts;
    println!("{} contacts: {cs:?}", cs.len());
    assert!(cs.len() >= 4, "{cs:?}");
    let links: std::collections::BTreeSet<u16> = cs.iter().map(|c| c.link).collect();
    assert_eq!(links.len(), 2, "contacts on both fingers: {cs:?}");
    for c in cs {
        let p = Vector3::from(c.point);
        let n = Vector3::from(c.normal);
        assert!(p.z.abs() < 1e-9, "{c:?} not on a contact line");
        assert!((p.y.abs() - R).abs() < 1e-9, "{c:?}");
        assert!((n - Vector3::y() * p.y.signum()).norm() < 1e-6, "{c:?}");
    }
    // Antipodal: each contact has a partner across the cylinder with the opposite normal.
    for c in cs {
        assert!(
            cs.iter().any(|d| (d.point[0] - c.point[0]).abs() < 1e-9
                && (d.point[1] + c.point[1]).abs() < 1e-9
                && (Vector3::from(d.normal) + Vector3::from(c.normal)).norm() < 1e-6),
            "{c:?} has no antipodal partner"
        );
    }
    let a = cs.iter().map(|c| c.point[0].abs()).fold(0.0, f64::max);
    assert!(
        cs.iter().all(|c| (c.point[0].abs() - a).abs() < 1e-9),
        "contacts at ±a along x: {cs:?}"
    );

    // ε: the analytic value, the exact hull here, the pipeline's.
    let mu = params.stability.friction;
    let rho = (R * R + (LENGTH / 2.0) * (LENGTH / 2.0)).sqrt();
    assert!(
        (object.max_radius - rho).abs() < 1e-9,
        "ρ {}",
        object.max_radius
    );
    assert!(object.centroid.coords.norm() < 1e-9);
    let k = std::f64::consts::SQRT_2 - 1.0;
    let zeta = k * a / (R + k * a / mu);
    let xi = zeta * a / (mu * R);
    let cy = 1.0 / (1.0 + zeta * zeta + xi * xi).sqrt();
    let analytic = mu * a * cy / rho;
    assert!(analytic < mu * a / rho, "below the pure twist");
    let pairs: Vec<(Point3<f64>, Vector3<f64>)> = cs
        .iter()
        .map(|c| (Point3::from(c.point), Vector3::from(c.normal)))
        .collect();
    let exact = exact_epsilon(&wrenches(&pairs, mu, rho));
    println!(
        "ε analytic {analytic:.9}, exact hull {exact:.9}, pipeline {:.9} (a = {a} m, ρ = {rho} m)",
        grasp.epsilon
    );
    assert!(
        (exact - analytic).abs() < 1e-9,
        "exact {exact} vs analytic {analytic}"
    );
    assert!(
        (grasp.epsilon - analytic).abs() < 1e-6,
        "pipeline {} vs analytic {analytic}",
        grasp.epsilon
    );
    assert!(grasp.stable);
    grasp
}

/// The Franka hand's one finger is found to be a parallel jaw from its kinematics: jaws that
/// move 1 m per metre of `finger_joint2` along the hand's ±y (hand.xml: each finger slides
/// along its y, the right one turned by π), the left finger and the right one; the open jaw's
/// grip is 2 × 0.04 m wide between the pads' inner faces (on each finger's y = 0 plane). The
/// SAH, whose fingers are revolute, has none.
#[test]
fn the_franka_finger_is_a_parallel_jaw_and_the_sah_has_none() {
    use graspdb_builder::adjustment::{HandStructure, ParallelJaw};
    let hand = franka();
    let structure = HandStructure::new(hand.model()).unwrap();
    let open = hand.preshape("open").unwrap();
    let jaws = ParallelJaw::find(&hand, &structure, &open);
    assert_eq!(jaws.len(), 1, "{jaws:?}");
    let jaw = &jaws[0];
    assert_eq!(jaw.joint, hand.joint_index("finger_joint2").unwrap());
    assert!((jaw.axis.y.abs() - 1.0).abs() < 1e-12, "{:?}", jaw.axis);
    for r in jaw.rates {
        assert!((r - 1.0).abs() < 1e-9, "{:?}", jaw.rates);
    }
    let left = hand.link_index("left_finger").unwrap();
    let right = hand.link_index("right_finger").unwrap();
    // Jaw A is the one that closes along +axis: the left finger (at +y) closes along −y.
    let (a, b) = if jaw.axis.y < 0.0 {
        (left, right)
    } else {
        (right, left)
    };
    assert!(jaw.sides[0][a] && jaw.sides[1][b], "{:?}", jaw.sides);
    assert_eq!(jaw.sides[0].iter().filter(|s| **s).count(), 1);
    let (anchor, _) = graspdb_builder::hand::contact_zone::anchor(&hand, &open);
    let grip = jaw.grip(&hand, &structure, &open, &anchor).unwrap();
    println!("open grip {grip:?}");
    assert!(
        (grip.width - 2.0 * (0.04 + PAD_FACE)).abs() < 1e-6,
        "{}",
        grip.width
    );
    assert!(grip.centre.y.abs() < 1e-9 && (grip.centre.z - PAD_Z).abs() < 0.01);
    assert!(
        (grip.approach - Vector3::z()).norm() < 1e-9,
        "{:?}",
        grip.approach
    );

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/hands/sah.toml");
    let sah =
        HandModel::from_toml_str(&std::fs::read_to_string(&path).unwrap(), "sah.toml").unwrap();
    let sah = HandKinematics::new(&sah).unwrap();
    let s = HandStructure::new(sah.model()).unwrap();
    for p in &sah.model().preshapes {
        let q = sah.preshape(&p.name).unwrap();
        assert!(ParallelJaw::find(&sah, &s, &q).is_empty(), "{}", p.name);
    }
}
