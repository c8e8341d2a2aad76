//! The object's cell grid (collision/object.rs) prunes whole cells before testing points;
//! penetration depth and contacts must be exactly those of a pass over every surface point.

use graspdb_builder::collision::{
    body_contacts, body_penetration, HandBody, ObjectModel, SuperellipsoidShape,
};
use graspdb_fixtures::analytic_meshes::{cylinder, SplitMix64};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// The grid prunes whole cells before testing points; depth and contacts must equal a
/// brute-force pass over every surface point (the definitions, with no grid at all).
#[test]
fn cell_pruning_matches_brute_force_over_every_point() {
    let mesh = cylinder(0.03, 0.16, 72, 48);
    let object = ObjectModel::new(&mesh, 0.002).unwrap();
    let mut rng = SplitMix64::new(0x2545_F491_4F6C_DD1D);
    let mut uniform = move || rng.next_f64();
    let (mut touching, mut penetrating) = (0, 0);
    for _ in 0..200 {
        let shape = SuperellipsoidShape {
            semi_axes: [
                0.005 + 0.03 * uniform(),
                0.005 + 0.02 * uniform(),
                0.005 + 0.01 * uniform(),
            ],
            exponents: [0.3 + 1.5 * uniform(), 0.3 + 1.5 * uniform()],
        };
        let t = Translation3::new(
            0.1 * uniform() - 0.05,
            0.1 * uniform() - 0.05,
            0.2 * uniform() - 0.02,
        );
        let axis = Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
        let r = UnitQuaternion::from_scaled_axis(axis * 6.0);
        let body = HandBody {
            link: 0,
            pose: Isometry3::from_parts(t, r),
            shape,
        };
        let inv = body.pose.inverse();
        // Brute force: every point, no box, no grid.
        let mut depth: f64 = 0.0;
        let mut contacts = Vec::new();
        for (i, q) in object.points.iter().enumerate() {
            let d = shape.radial_distance(&(inv * q));
            if d < 0.0 {
                depth = depth.max(-d);
            }
            if d <= 0.006 {
                contacts.push(i as u32);
            }
        }
        let (dist, inside) = object.surface_distance(&Point3::from(t.vector));
        if inside {
            let [a1, a2, a3] = shape.semi_axes;
            depth = depth.max(dist + a1.min(a2).min(a3));
        }
        let got = body_penetration(&object, &body, f64::INFINITY);
        assert!((got - depth).abs() < 1e-15, "{got} vs {depth}");
        let mut out = Vec::new();
        body_contacts(&object, &body, 0.006, &mut out);
        out.sort_unstable();
        assert_eq!(out, contacts);
        touching += usize::from(!contacts.is_empty());
        penetrating += usize::from(depth > 0.0);
    }
    // The random bodies exercise both outcomes.
    assert!(
        touching > 20 && penetrating > 20,
        "{touching} {penetrating}"
    );
    assert!(penetrating < 200);
}
