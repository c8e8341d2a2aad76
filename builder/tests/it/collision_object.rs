//! The object model behind contacts and penetration (`collision::object`) on a cube, whose
//! distances, centroid and radius are known in closed form.

use graspdb_builder::collision::object::ObjectModel;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::cube;
use nalgebra::Point3;

/// `surface_distance` answers inside/outside and distance from one projection; it must
/// agree with `contains` and with the cube's analytic distances.
#[test]
fn surface_distance_matches_contains_and_the_cube() {
    let m = ObjectModel::new(&cube(0.1), 0.002).unwrap();
    for (p, dist, inside) in [
        (Point3::new(0.05, 0.05, 0.03), 0.03, true),
        (Point3::new(0.05, 0.01, 0.05), 0.01, true),
        (Point3::new(0.15, 0.05, 0.05), 0.05, false),
        (Point3::new(0.13, 0.14, 0.05), 0.05, false),
        (Point3::new(0.05, 0.05, -0.002), 0.002, false),
    ] {
        let (d, i) = m.surface_distance(&p);
        assert_eq!(i, inside, "{p}");
        assert_eq!(i, m.contains(&p), "{p}");
        assert!((d - dist).abs() < 1e-12, "{p}: {d} vs {dist}");
    }
}

#[test]
fn cube_model_inside_centroid_and_spacing() {
    let m = ObjectModel::new(&cube(0.1), 0.002).unwrap();
    assert!((m.centroid - Point3::new(0.05, 0.05, 0.05)).norm() < 1e-12);
    assert!((m.max_radius - 0.05 * 3f64.sqrt()).abs() < 1e-12);
    assert!(m.contains(&Point3::new(0.05, 0.05, 0.05)));
    assert!(!m.contains(&Point3::new(0.15, 0.05, 0.05)));
    // Every point of a face is within `spacing` of a sample (probe a few).
    for probe in [
        Point3::new(0.0313, 0.0771, 0.0),
        Point3::new(0.1, 0.0501, 0.0999),
        Point3::new(0.0007, 0.1, 0.0333),
    ] {
        let nearest = m
            .points
            .iter()
            .map(|q| (q - probe).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(nearest <= 0.002, "{probe}: {nearest}");
    }
    // The grid query returns exactly the points in a box (checked by brute force).
    let (lo, hi) = (
        Point3::new(0.02, 0.03, -0.01),
        Point3::new(0.04, 0.05, 0.01),
    );
    let in_box = |i: usize| {
        let p = m.points[i];
        (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k])
    };
    let mut got = Vec::new();
    m.for_points_in_box(&lo, &hi, |i| {
        if in_box(i) {
            got.push(i);
        }
        true
    });
    got.sort();
    let want: Vec<usize> = (0..m.points.len()).filter(|&i| in_box(i)).collect();
    assert_eq!(got, want);
    assert!(!want.is_empty());
}

#[test]
fn bad_input_is_an_error() {
    assert!(ObjectModel::new(&SurfaceMesh::default(), 0.002).is_err());
    assert!(ObjectModel::new(&cube(0.1), 0.0).is_err());
    assert!(ObjectModel::new(&cube(0.1), f64::NAN).is_err());
}
