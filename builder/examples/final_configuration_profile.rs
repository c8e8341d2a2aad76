//! Times the sub-stages of the final configuration (palm, fingers, whole-hand check, contacts,
//! ε) over the same candidates as `benches/final_configuration.rs` (SAH `paper_closed`, 150
//! descriptor samples, top 12 placements), one thread, release build:
//!
//! `cargo run --release -p graspdb-builder --example final_configuration_profile`
//!
//! Wall-clock sums from `Instant`, so only indicative on a loaded machine; the criterion bench
//! is the figure of record.

use graspdb_builder::adjustment::{
    adjust_fingers, adjust_palm, free_threshold, links_penetration, palm_neighbourhood,
    ArticulatedHand, HandStructure, PalmStart,
};
use graspdb_builder::collision::ObjectModel;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::{
    contact_pairs, describe_hand_patch, describe_object, friction_model,
};
use graspdb_builder::stability::contacts::hand_contacts;
use graspdb_builder::stability::grasp_quality;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::HandModel;
use nalgebra::{Point3, Vector3};
use std::time::{Duration, Instant};

const PRESHAPE: &str = "paper_closed";
const REPEAT: usize = 5;

fn run(name: &str, mesh: &SurfaceMesh, kin: &HandKinematics, params: &BuildParameters) {
    let structure = HandStructure::new(kin.model()).unwrap();
    let joints = kin.preshape(PRESHAPE).unwrap();
    let (hand, _) = describe_hand_patch(kin, PRESHAPE, params, &Default::default()).unwrap();
    let descriptors = describe_object(mesh, params, &Default::default()).unwrap();
    let matched =
        graspdb_builder::matching::match_object(&hand, &descriptors, &params.matching).unwrap();
    let object = ObjectModel::new(mesh, params.adjustment.surface_spacing).unwrap();
    let adj = &params.adjustment;
    let tol = free_threshold(adj);
    let mut t = [Duration::ZERO; 5];
    let (mut n, mut palm_tested, mut finger_evals, mut stable) = (0usize, 0usize, 0usize, 0usize);
    let (mut contacts_total, mut contacts_unique) = (0usize, 0usize);
    for _ in 0..REPEAT {
        for p in matched
            .placements
            .iter()
            .take(params.matching.top_candidates as usize)
        {
            let Some(d) = descriptors.get(p.sample as usize) else {
                continue;
            };
            n += 1;
            let s = Instant::now();
            let hood = palm_neighbourhood(adj, &Vector3::from(d.frame[2]));
            let start = PalmStart {
                pose: p.pose.to_isometry().unwrap(),
                pivot: Point3::from(d.position),
                joints: &joints,
            };
            let palm = adjust_palm(kin, &structure, &object, &start, &hood, adj);
            t[0] += s.elapsed();
            let Some(palm) = palm else { continue };
            palm_tested += palm.tested;
            let s = Instant::now();
            let fingers = adjust_fingers(kin, &structure, &object, &palm.pose, &joints, adj);
            t[1] += s.elapsed();
            finger_evals += fingers.evaluations;
            let s = Instant::now();
            let all = vec![true; structure.palm_links.len()];
            let pen = links_penetration(kin, &object, &palm.pose, &fingers.joints, &all, tol);
            t[2] += s.elapsed();
            if fingers.penetrating() || pen > tol {
                continue;
            }
            let s = Instant::now();
            let bodies: Vec<_> = kin
                .root_bodies(&fingers.joints)
                .into_iter()
                .map(|b| b.moved(&palm.pose))
                .collect();
            let st = &params.stability;
            let contacts = hand_contacts(
                &object,
                &bodies,
                st.contact_distance,
                st.contacts_per_link as usize,
            );
            t[3] += s.elapsed();
            let s = Instant::now();
            let model = friction_model(params, &object);
            let pairs = contact_pairs(&contacts);
            let mut uniq: Vec<[u64; 3]> = pairs
                .iter()
                .map(|(p, _)| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
                .collect();
            uniq.sort_unstable();
            uniq.dedup();
            contacts_total += pairs.len();
            contacts_unique += uniq.len();
            if grasp_quality(&pairs, &model)
                .map(|q| q.stable)
                .unwrap_or(false)
            {
                stable += 1;
            }
            t[4] += s.elapsed();
        }
    }
    let per = |d: Duration| d.as_secs_f64() * 1e3 / n.max(1) as f64;
    println!(
        "{name}: {} candidates × {REPEAT}; per candidate ms: palm {:.2} (tested {:.0}), fingers {:.2} ({:.0} evals), check {:.2}, contacts {:.2}, epsilon {:.2} ({} contacts, {} distinct points); stable {}",
        n / REPEAT,
        per(t[0]),
        palm_tested as f64 / n.max(1) as f64,
        per(t[1]),
        finger_evals as f64 / n.max(1) as f64,
        per(t[2]),
        per(t[3]),
        per(t[4]),
        contacts_total / REPEAT,
        contacts_unique / REPEAT,
        stable / REPEAT
    );
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let model = HandModel::from_toml_str(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    let kin = HandKinematics::new(&model).unwrap();
    let mut params = BuildParameters::default();
    params.sampling.samples = 150;
    params.matching.top_candidates = 12;
    run(
        "cylinder",
        &graspdb_fixtures::analytic_meshes::cylinder(0.03, 0.16, 72, 48),
        &kin,
        &params,
    );
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/objects/demo_mug.ply");
    let mug = graspdb_builder::mesh::io::load_mesh(std::path::Path::new(demo))
        .unwrap()
        .mesh;
    run("demo_mug", &mug, &kin, &params);
    if let Some(path) = graspdb_fixtures::shared_data::shared_file("meshes/mug_laas_move3d.off") {
        let mut m = graspdb_builder::mesh::io::load_mesh(&path).unwrap().mesh;
        graspdb_builder::mesh::scale::scale_to_longest_side(&mut m, 0.3);
        run("paper_mug", &m, &kin, &params);
    }
}
