//! Finding the hand's own surface: an object made of the imprint of the hand's palmar surface
//! (cut around the contact zone and closed into a thin slab) is matched against the hand patch;
//! the top placement must put the hand back where it came from (identity pose) within 2 mm and
//! 3°.

use graspdb_builder::descriptor::patch::{describe_samples, DescriptorParams};
use graspdb_builder::geodesic::fast_marching::FastMarching;
use graspdb_builder::geodesic::topology::MeshTopology;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::matching::hand_patch::hand_patch;
use graspdb_builder::matching::match_object;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::params::{GeodesicParams, HandMeshParams, MatchingParams};
use graspdb_schema::HandModel;
use nalgebra::{Point3, Vector3};
use std::collections::HashMap;

fn sah() -> HandKinematics {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let model = HandModel::from_toml_str(&text, path).unwrap();
    HandKinematics::new(&model).unwrap()
}

/// The faces of `mesh` whose three vertices lie within geodesic distance `radius` of `centre`,
/// closed into a slab: the cut surface with reversed orientation (its outward normal is the
/// hand's inward one), a copy offset by `thickness` along the hand's outward normals with the
/// original orientation, and side walls along the cut's boundary. Returns the slab and the
/// index of `centre` in it.
fn imprint(mesh: &SurfaceMesh, centre: u32, radius: f64, thickness: f64) -> (SurfaceMesh, u32) {
    let topo = MeshTopology::new(mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let field = fm.run(mesh, &topo, centre, radius);
    let inside = |v: u32| field.distance(v) < radius;
    let faces: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&v| inside(v)))
        .collect();
    let mut index: HashMap<u32, u32> = HashMap::new();
    let mut front = Vec::new();
    for t in &faces {
        for &v in t {
            index.entry(v).or_insert_with(|| {
                front.push(v);
                (front.len() - 1) as u32
            });
        }
    }
    let n = front.len() as u32;
    let mut positions: Vec<Point3<f64>> =
        front.iter().map(|&v| mesh.positions[v as usize]).collect();
    positions.extend(
        front
            .iter()
            .map(|&v| mesh.positions[v as usize] + mesh.normals[v as usize] * thickness),
    );
    let mut triangles = Vec::new();
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &faces {
        let [a, b, c] = [index[&t[0]], index[&t[1]], index[&t[2]]];
        triangles.push([a, c, b]);
        triangles.push([a + n, b + n, c + n]);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            *directed.entry((p, q)).or_default() += 1;
        }
    }
    // Boundary edges: a → b in the hand orientation with no b → a.
    for (&(a, b), _) in directed
        .iter()
        .filter(|(&(a, b), _)| !directed.contains_key(&(b, a)))
    {
        triangles.push([a, b, b + n]);
        triangles.push([a, b + n, a + n]);
    }
    (SurfaceMesh::new(positions, triangles), index[&centre])
}

#[test]
fn top_placement_lands_on_the_hand_imprint() {
    let kin = sah();
    let geodesic = GeodesicParams::default();
    let hand = hand_patch(&kin, "paper_closed", &HandMeshParams::default(), &geodesic).unwrap();
    let (object, centre) = imprint(
        &hand.mesh.mesh,
        hand.mesh.contact_vertex,
        geodesic.radius + 0.015,
        0.004,
    );
    let mut samples = sample_vertices(&object, 400, 7);
    if !samples.contains(&centre) {
        samples.push(centre);
    }
    let descriptors: Vec<_> =
        describe_samples(&object, &samples, &DescriptorParams::from(&geodesic))
            .into_iter()
            .filter_map(Result::ok)
            .collect();
    let out = match_object(&hand.descriptor, &descriptors, &MatchingParams::default()).unwrap();
    let top = out.placements.first().expect("at least one placement");
    let t = Vector3::from(top.pose.translation);
    let q = top.pose.to_isometry().unwrap().rotation;
    eprintln!(
        "top: sample {} vertex {} Ds {:.3e}, |t| = {:.2} mm, angle {:.2}°; counts {} {} {}",
        top.sample,
        descriptors[top.sample as usize].vertex,
        top.dissimilarity,
        t.norm() * 1e3,
        q.angle().to_degrees(),
        out.pruned_by_shape_index,
        out.pruned_by_symmetry,
        out.scored
    );
    // The true pose is the identity (the slab is built in the hand-root frame): the placed
    // contact centre must land within 2 mm of where it came from.
    let placed = Point3::from(t) + q * Vector3::from(hand.descriptor.position);
    let error = (placed - Point3::from(hand.descriptor.position)).norm();
    assert!(error < 0.002, "contact centre {} mm off", error * 1e3);
    assert!(
        q.angle() < 3f64.to_radians(),
        "rotation {}°",
        q.angle().to_degrees()
    );
}
