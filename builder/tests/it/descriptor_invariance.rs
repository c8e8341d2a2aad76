//! Descriptors are invariant to a rigid motion of the mesh and to where the circles' traced
//! polylines happen to start (face order, corner order), up to a cyclic shift of each circle.

use graspdb_builder::descriptor::{describe_samples, DescriptorParams};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::{height_field, SplitMix64};
use graspdb_schema::PatchDescriptor;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// An asymmetric, non-umbilic test surface: an off-centre bump on a gentle cylinder.
fn surface() -> SurfaceMesh {
    height_field(0.1, 80, |x, y| {
        0.006 * (-((x - 0.01).powi(2) + (y + 0.004).powi(2)) / 1e-4).exp() - x * x / 0.2
    })
}

const SAMPLES: [u32; 3] = [40 * 81 + 40, 35 * 81 + 44, 45 * 81 + 37];

/// Max |a − b| over each circle's normal variation, minimised over cyclic shifts of b.
fn circle_difference(a: &PatchDescriptor, b: &PatchDescriptor) -> f64 {
    let k = a.points as usize;
    (0..a.circles as usize)
        .map(|m| {
            let (ca, cb) = (a.circle(m), b.circle(m));
            (0..k)
                .map(|s| {
                    (0..k)
                        .map(|i| (ca[i] - cb[(i + s) % k]).abs() as f64)
                        .fold(0.0, f64::max)
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn assert_same(a: &PatchDescriptor, b: &PatchDescriptor, motion: &Isometry3<f64>) {
    assert!(
        (a.shape_index - b.shape_index).abs() < 1e-3,
        "Si {} vs {}",
        a.shape_index,
        b.shape_index
    );
    assert!((a.kappa_min - b.kappa_min).abs() < 1e-3 * (1.0 + a.kappa_min.abs()));
    assert!((a.kappa_max - b.kappa_max).abs() < 1e-3 * (1.0 + a.kappa_max.abs()));
    assert!(
        (a.symmetry_distance - b.symmetry_distance).abs() < 1e-3 * a.symmetry_distance + 1e-6,
        "Sd {} vs {}",
        a.symmetry_distance,
        b.symmetry_distance
    );
    assert!(
        circle_difference(a, b) < 1e-4,
        "circles differ by {}",
        circle_difference(a, b)
    );
    let pa = motion * Point3::from(a.position);
    assert!((pa - Point3::from(b.position)).norm() < 1e-9);
    // The frame follows the motion (λmin's sign is fixed intrinsically).
    for row in 0..3 {
        let ra = motion.rotation * Vector3::from(a.frame[row]);
        assert!(
            (ra - Vector3::from(b.frame[row])).norm() < 1e-3,
            "frame row {row}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 4, ..ProptestConfig::default() })]
    #[test]
    fn descriptors_are_invariant_to_rigid_motions(
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in -3.0f64..3.0,
        shift in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let axis = Vector3::from(axis);
        prop_assume!(axis.norm() > 0.1);
        let motion = Isometry3::from_parts(
            Translation3::from(Vector3::from(shift)),
            UnitQuaternion::from_scaled_axis(axis.normalize() * angle),
        );
        let mesh = surface();
        let mut moved = mesh.clone();
        moved.map_positions(|p| motion * p);
        let params = DescriptorParams::default();
        let a = describe_samples(&mesh, &SAMPLES, &params);
        let b = describe_samples(&moved, &SAMPLES, &params);
        for (a, b) in a.iter().zip(&b) {
            assert_same(a.as_ref().unwrap(), b.as_ref().unwrap(), &motion);
        }
    }
}

#[test]
fn descriptors_do_not_depend_on_face_or_corner_order() {
    let mesh = surface();
    // Shuffle the faces and rotate each face's corners: the traced polylines start elsewhere.
    let mut rng = SplitMix64::new(99);
    let mut faces = mesh.triangles.clone();
    for i in (1..faces.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        faces.swap(i, j);
    }
    for f in &mut faces {
        f.rotate_left((rng.next_u64() % 3) as usize);
    }
    let shuffled = SurfaceMesh::new(mesh.positions.clone(), faces);
    let params = DescriptorParams::default();
    let a = describe_samples(&mesh, &SAMPLES, &params);
    let b = describe_samples(&shuffled, &SAMPLES, &params);
    for (a, b) in a.iter().zip(&b) {
        assert_same(
            a.as_ref().unwrap(),
            b.as_ref().unwrap(),
            &Isometry3::identity(),
        );
    }
}
