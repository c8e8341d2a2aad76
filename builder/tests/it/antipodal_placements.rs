//! `matching::antipodal` against analytic truth: on a sphere every inward ray from a surface
//! point leaves through the antipode, so each chord is a diameter through the centre with the
//! exit normal along it; on a cylinder a ray from the side crosses the axis (chord = the
//! diameter) and a ray from a cap runs the height. The jaw used here is written out by hand (a
//! `JawGrip`), not derived from a hand file.

use graspdb_builder::adjustment::parallel_jaw::JawGrip;
use graspdb_builder::collision::ObjectModel;
use graspdb_builder::matching::antipodal::{antipodal_placements, APPROACHES};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::describe_object;
use graspdb_fixtures::analytic_meshes::{cylinder, icosphere};
use graspdb_schema::params::BuildParameters;
use graspdb_schema::PatchDescriptor;
use nalgebra::{Point3, Vector3};

const MU: f64 = 0.5;

/// A jaw closing along the hand's y, approaching along z, gripping 0.1 m in front of the root.
fn grip(width: f64) -> JawGrip {
    JawGrip {
        axis: Vector3::y(),
        approach: Vector3::z(),
        centre: Point3::new(0.0, 0.0, 0.1),
        width,
    }
}

fn described(mesh: &SurfaceMesh) -> (ObjectModel, Vec<PatchDescriptor>) {
    let mut params = BuildParameters::default();
    params.sampling.samples = 120;
    params.geodesic.radius = 0.01;
    let d = describe_object(mesh, &params, &Default::default()).unwrap();
    (
        ObjectModel::new(mesh, params.adjustment.surface_spacing).unwrap(),
        d,
    )
}

#[test]
fn sphere_chords_are_diameters_through_the_centre() {
    let r = 0.02;
    let mesh = icosphere(r, 2500);
    let (object, descriptors) = described(&mesh);
    assert!(descriptors.len() > 100);
    let jaw = grip(0.08);
    let placed = antipodal_placements(&object, &descriptors, &jaw, MU);
    assert_eq!(
        placed.len(),
        APPROACHES * descriptors.len(),
        "every chord is kept"
    );
    for w in placed.windows(2) {
        assert!(w[0].dissimilarity <= w[1].dissimilarity, "sorted by angle");
    }
    for p in &placed {
        let d = &descriptors[p.sample as usize];
        let radial = Vector3::from(d.position).normalize();
        let n = Vector3::from(d.frame[2]);
        let pose = p.pose.to_isometry().unwrap();
        // The grip centre lands on the chord's midpoint, the centre (to the facets' sagitta).
        let mid = pose * jaw.centre;
        assert!(mid.coords.norm() < 5e-4, "midpoint {mid:?}");
        // Jaw A closes along the chord, into the object: the sample's inward normal, which is
        // the radius to within the mesh's vertex normals (under 1°); the palm approaches
        // across it.
        let closes = pose.rotation * jaw.axis;
        assert!(closes.dot(&-n) > 1.0 - 1e-9);
        assert!(closes.dot(&-radial) > 1f64.to_radians().cos());
        assert!((pose.rotation * jaw.approach).dot(&n).abs() < 1e-9);
        // The exit normal is the chord's direction up to the facets (a few degrees).
        assert!(p.dissimilarity < 5f64.to_radians(), "{}", p.dissimilarity);
    }
    // The approaches of one sample go round the chord every 360°/8.
    let first: Vec<_> = placed
        .iter()
        .filter(|p| p.sample == placed[0].sample)
        .map(|p| p.pose.to_isometry().unwrap().rotation * jaw.approach)
        .collect();
    assert_eq!(first.len(), APPROACHES);
    for (i, a) in first.iter().enumerate() {
        let next = first
            .iter()
            .filter(|b| (a.dot(b) - 45f64.to_radians().cos()).abs() < 1e-9);
        assert_eq!(next.count(), 2, "approach {i}: two neighbours 45° away");
    }
    // A jaw that opens less than the diameter holds nothing.
    assert!(antipodal_placements(&object, &descriptors, &grip(2.0 * r - 1e-3), MU).is_empty());
}

#[test]
fn cylinder_side_chords_cross_the_axis_and_cap_chords_are_too_long() {
    let (r, h) = (0.015, 0.1);
    let mesh = cylinder(r, h, 64, 40);
    let (object, descriptors) = described(&mesh);
    // Opens wider than the diameter, narrower than the height.
    let jaw = grip(0.05);
    let placed = antipodal_placements(&object, &descriptors, &jaw, MU);
    let mut side = 0;
    for p in &placed {
        let d = &descriptors[p.sample as usize];
        let n = Vector3::from(d.frame[2]);
        assert!(
            n.z.abs() < 0.99,
            "sample {} on a cap: its chord is the height {h}, wider than the jaw",
            p.sample
        );
        if n.z.abs() > 1e-6 {
            continue; // a rim sample, whose vertex normal leans towards the cap
        }
        side += 1;
        let pose = p.pose.to_isometry().unwrap();
        let mid = pose * jaw.centre;
        let p0 = Point3::from(d.position);
        assert!(mid.x.hypot(mid.y) < 5e-4, "midpoint {mid:?} off the axis");
        assert!((mid.z - p0.z).abs() < 1e-9, "the chord is horizontal");
        assert!(p.dissimilarity < 3f64.to_radians());
    }
    assert!(side > 0, "no side sample kept");
}
