//! Cylinder ranking: the closed preshape's hand patch matches a cylinder whose radius fits it
//! better than a flat plate or a sphere of very different curvature.

use graspdb_builder::descriptor::patch::{describe_samples, DescriptorParams};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::matching::hand_patch::hand_patch;
use graspdb_builder::matching::match_object;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::{cylinder, icosphere, planar_grid};
use graspdb_schema::params::{GeodesicParams, HandMeshParams, MatchingParams};
use graspdb_schema::{HandModel, PatchDescriptor};

fn describe(mesh: &SurfaceMesh) -> Vec<PatchDescriptor> {
    let samples = sample_vertices(mesh, 150, 3);
    describe_samples(mesh, &samples, &DescriptorParams::default())
        .into_iter()
        .filter_map(Result::ok)
        .collect()
}

#[test]
fn closed_preshape_prefers_the_fitting_cylinder() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let kin = HandKinematics::new(&HandModel::from_toml_str(&text, path).unwrap()).unwrap();
    let hand = hand_patch(
        &kin,
        "paper_closed",
        &HandMeshParams::default(),
        &GeodesicParams::default(),
    )
    .unwrap()
    .descriptor;
    // Negated normals: the palm wraps like the outside of a cylinder, κmax > 0.
    assert!(hand.kappa_max > 0.0, "hand κmax = {}", hand.kappa_max);
    let r = (1.0 / hand.kappa_max).clamp(0.015, 0.2);
    let fitting = cylinder(
        r,
        0.25,
        ((std::f64::consts::TAU * r / 0.002) as usize).max(48),
        125,
    );
    let plate = planar_grid(0.25, 120);
    let sphere = icosphere((r / 2.0).max(0.011), 4000);

    let everything = MatchingParams {
        shape_index_tolerance: 2.0,
        symmetry_keep: 1.0,
        ..MatchingParams::default()
    };
    let best = |mesh: &SurfaceMesh, params: &MatchingParams| {
        match_object(&hand, &describe(mesh), params)
            .unwrap()
            .placements
            .first()
            .map(|p| p.dissimilarity)
    };
    let c = best(&fitting, &everything).unwrap();
    let p = best(&plate, &everything).unwrap();
    let s = best(&sphere, &everything).unwrap();
    eprintln!(
        "hand Si {:.3}, r {:.1} mm: best Ds cylinder {c:.3}, plate {p:.3}, sphere {s:.3}",
        hand.shape_index,
        r * 1e3
    );
    assert!(c < p && c < s);
    // With the paper's filters (ΔS = 0.3) the outcome depends on the hand patch's shape
    // index: the closed SAH patch is saddle-like (the phalanges are convex across, the curl is
    // concave along), so a cylinder side (Si = 0.5) may be pruned. Only record it.
    let defaults = MatchingParams::default();
    eprintln!(
        "with default filters: cylinder {:?}, plate {:?}, sphere {:?}",
        best(&fitting, &defaults),
        best(&plate, &defaults),
        best(&sphere, &defaults)
    );
}
