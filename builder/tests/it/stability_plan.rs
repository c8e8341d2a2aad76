//! The whole pipeline on procedural objects: the demo mug grasped with the cylindrical
//! preshape gives stable grasps that pass an independent penetration check and whose ε
//! recomputed from the contacts is above the floor; an object far too large for the hand gives
//! none, with the reason.
//!
//! The first test used a 30 mm cylinder with `paper_closed`. Its stable grasps came from the
//! SAH thumb passing 10–16 mm through the forefinger (issue 14); with the preshape re-posed and
//! the thumb stopping on the forefinger, that cylinder gets one placement whose thumb never
//! reaches it (ε = 0, at 150 to 1000 samples; nor do radii 20–50 mm at 150), so the test now uses an object
//! this hand does grasp.

use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::plan_object;
use graspdb_builder::stability::{grasp_quality, FrictionModel};
use graspdb_fixtures::analytic_meshes::fan_capped_cylinder;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::HandModel;
use nalgebra::{Point3, Vector3};

fn sah() -> (HandModel, HandKinematics) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let model = HandModel::from_toml_str(&text, path).unwrap();
    let kin = HandKinematics::new(&model).unwrap();
    (model, kin)
}

fn params() -> BuildParameters {
    let mut p = BuildParameters::default();
    p.sampling.samples = 150; // enough patches on a cylinder, fast in the test profile
    p.matching.top_candidates = 12;
    p
}

/// Independent check: points on the mesh at ~0.7 mm (vertices, and a dense barycentric
/// lattice per face) against each body's inside-outside function written out here; the
/// radial depth |p|(F^(−ε1/2) − 1) must not exceed 0.5 mm.
fn deepest_penetration(mesh: &SurfaceMesh, g: &graspdb_schema::Grasp) -> f64 {
    let mut worst: f64 = 0.0;
    for b in &g.bodies {
        let iso = b.pose.to_isometry().unwrap();
        let inv = iso.inverse();
        let [a1, a2, a3] = b.semi_axes;
        let [e1, e2] = b.exponents;
        let reach = a1.max(a2).max(a3) * 1.8;
        let c = iso.translation.vector;
        for t in &mesh.triangles {
            let [p0, p1, p2] = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
            if [p0, p1, p2]
                .iter()
                .all(|q| (q.coords - c).norm() > reach + 0.02)
            {
                continue;
            }
            let longest = (p1 - p0).norm().max((p2 - p1).norm()).max((p0 - p2).norm());
            let n = (longest / 0.0007).ceil() as usize;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (wa, wb) = (i as f64 / n as f64, j as f64 / n as f64);
                    let q =
                        Point3::from(p0.coords * wa + p1.coords * wb + p2.coords * (1.0 - wa - wb));
                    let pb = inv * q;
                    let f = ((pb.x / a1).abs().powf(2.0 / e2) + (pb.y / a2).abs().powf(2.0 / e2))
                        .powf(e2 / e1)
                        + (pb.z / a3).abs().powf(2.0 / e1);
                    if f < 1.0 && f > 0.0 {
                        worst = worst.max(pb.coords.norm() * (f.powf(-e1 / 2.0) - 1.0));
                    }
                }
            }
        }
    }
    worst
}

/// Volume centroid of a closed outward mesh (sum over the tetrahedra origin–face, each at a
/// quarter of its vertices' sum) and the largest vertex distance from it: the pipeline's
/// torque centre and scale, written out independently.
fn centroid_and_radius(mesh: &SurfaceMesh) -> (Point3<f64>, f64) {
    let (mut v, mut c) = (0.0, Vector3::zeros());
    for t in &mesh.triangles {
        let [a, b, d] = [0, 1, 2].map(|k| mesh.positions[t[k] as usize].coords);
        let vol = a.dot(&b.cross(&d)) / 6.0;
        v += vol;
        c += vol * (a + b + d) / 4.0;
    }
    let c = Point3::from(c / v);
    let rho = mesh
        .positions
        .iter()
        .map(|p| (p - c).norm())
        .fold(0.0, f64::max);
    (c, rho)
}

#[test]
fn mug_with_the_cylindrical_preshape_has_verified_stable_grasps() {
    let (_, kin) = sah();
    let mesh = graspdb_fixtures::demo_objects::mug();
    let plan = plan_object(&mesh, &kin, "cylindrical", &params(), &Default::default()).unwrap();
    let stable: Vec<_> = plan.grasps.iter().filter(|g| g.stable).collect();
    assert!(!stable.is_empty(), "no stable grasp: {:?}", plan.reasons);
    let (centroid, rho) = centroid_and_radius(&mesh);
    for g in stable {
        let d = deepest_penetration(&mesh, g);
        assert!(
            d <= 0.0005,
            "grasp from placement {}: depth {d}",
            g.placement_rank
        );
        let contacts: Vec<_> = g
            .contacts
            .iter()
            .map(|c| (Point3::from(c.point), Vector3::from(c.normal)))
            .collect();
        let model = FrictionModel {
            mu: 0.5,
            edges: 8,
            torque_scale: rho,
            centre: centroid,
        };
        let q = grasp_quality(&contacts, &model).unwrap();
        assert!(q.epsilon > 1e-3, "recomputed ε = {}", q.epsilon);
        assert!(
            (q.epsilon - g.epsilon).abs() < 1e-6 * g.epsilon.max(1.0),
            "recomputed ε {} vs {}",
            q.epsilon,
            g.epsilon
        );
    }
}

#[test]
fn oversized_object_has_no_stable_grasp_and_says_why() {
    let (_, kin) = sah();
    // A 1.2 m thick drum: the hand spans ~0.25 m.
    let mesh = fan_capped_cylinder(0.6, 1.2, 96, 48);
    let plan = plan_object(&mesh, &kin, "paper_closed", &params(), &Default::default()).unwrap();
    assert!(plan.grasps.iter().all(|g| !g.stable));
    let first = plan.reasons.first().expect("a reason");
    assert!(
        first.contains("hand cannot open wide enough"),
        "{:?}",
        plan.reasons
    );
}
