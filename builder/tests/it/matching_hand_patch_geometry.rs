//! The SAH `paper_closed` hand patch is a saddle because of the hand's geometry, not because of
//! a sign or frame error (see `docs/design/matching.md` §5). Each check compares the
//! descriptor with facts read off the hand file, independent of the descriptor code:
//!
//! - the patch normal is the negated palmar direction of the contact link (the hand file's
//!   `contact_zone.palmar`, posed by forward kinematics);
//! - κmax > 0 runs along the middle phalanx (the curl: the palmar side of a flexed finger is
//!   concave, so convex once the normals are negated) and κmin < 0 runs across it (the
//!   phalanx's cross-section is convex, so concave once negated);
//! - the curl radius 1/κmax is of the order of the inradius of the finger's joint polygon
//!   minus the palmar half-depth: joints 30 mm apart, each flexed 0.698 rad, palmar face 12 mm
//!   inside the joint axes, r = 15 mm / tan(0.349) − 12 mm ≈ 29 mm; accepted within [15, 60] mm;
//! - a quadric fit of the inner four circles alone (r ≤ 15 mm, the palmar face of the
//!   phalanx) is a saddle too: the middle phalanx fitted to its LAAS link mesh has a nearly
//!   elliptic cross-section (ε2 = 0.876, 27 × 28 mm), which bends across the finger right
//!   from the centre. (The earlier box-like body, section exponent 4, was flat there and gave
//!   a cylinder-like inner fit.)

use graspdb_builder::descriptor::patch::{describe_patch, DescriptorParams};
use graspdb_builder::descriptor::quadric::{Curvatures, Quadric};
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::hand::contact_zone::anchor;
use graspdb_builder::hand::hand_mesh::hand_mesh;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_schema::params::{GeodesicParams, HandMeshParams};
use graspdb_schema::HandModel;
use nalgebra::Vector3;

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

#[test]
fn closed_hand_patch_saddle_is_curl_along_and_finger_section_across() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let kin = HandKinematics::new(&HandModel::from_toml_str(&text, path).unwrap()).unwrap();
    let joints = kin.preshape("paper_closed").unwrap();
    let hm = hand_mesh(&kin, &joints, HandMeshParams::default().grid_spacing).unwrap();
    let params = DescriptorParams::from(&GeodesicParams::default());
    let topo = MeshTopology::new(&hm.mesh);
    let mut fm = FastMarching::new(hm.mesh.vertex_count());
    let described =
        describe_patch(&hm.mesh, &topo, &mut fm, hm.contact_vertex, &params, true).unwrap();
    let d = &described.descriptor;

    // The contact link's axes from forward kinematics (link +y along the phalanx, x across).
    let link = kin.link_index(&kin.model().contact_zone.link).unwrap();
    let pose = kin.link_poses(&joints)[link];
    let along = pose.rotation * Vector3::y();
    let across = pose.rotation * Vector3::x();
    let (_, palmar) = anchor(&kin, &joints);

    let (lmin, lmax, n) = (v(d.frame[0]), v(d.frame[1]), v(d.frame[2]));
    assert!(
        n.dot(&palmar) < -0.99,
        "patch normal {n:?} is not the negated palmar direction {palmar:?}"
    );
    assert!(
        d.kappa_min < 0.0 && d.kappa_max > 0.0,
        "not a saddle: {d:?}"
    );
    assert!(
        lmin.dot(&across).abs() > 0.9,
        "λmin {lmin:?} is not across the phalanx ({across:?})"
    );
    assert!(
        lmax.dot(&along).abs() > 0.9,
        "λmax {lmax:?} is not along the phalanx ({along:?})"
    );
    let curl_radius = 1.0 / d.kappa_max;
    assert!(
        (0.015..=0.060).contains(&curl_radius),
        "curl radius {curl_radius} m, expected about 0.029 m"
    );

    // Inner four circles only, in the descriptor's frame.
    let c = v(d.position);
    let pts = described.circles.points.iter().take(4).flatten().map(|q| {
        let r = q.coords - c;
        [r.dot(&lmin), r.dot(&lmax), r.dot(&n)]
    });
    let inner = Curvatures::from_quadric(&Quadric::fit(pts, 0.015).unwrap(), 0.015);
    eprintln!(
        "paper_closed hand patch: κ [{:.1}, {:.1}] 1/m, Si {:.3}; inner four circles κ [{:.1}, {:.1}]",
        d.kappa_min, d.kappa_max, d.shape_index, inner.kappa_min, inner.kappa_max
    );
    assert!(
        inner.kappa_min < 0.0 && inner.kappa_max > 0.0,
        "inner fit κ [{}, {}] is not a saddle",
        inner.kappa_min,
        inner.kappa_max
    );
}
