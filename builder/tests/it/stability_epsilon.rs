//! Ferrari–Canny ε (L1) against values and laws derived by hand, and the stability verdict
//! (ε above the floor) on contacts whose ε is bounded independently.

use graspdb_builder::stability::{
    epsilon_l1, epsilon_l1_full_hull, grasp_quality, is_stable, primitive_wrenches, FrictionModel,
    EPSILON_FLOOR,
};
use nalgebra::{Point3, Rotation3, Unit, Vector3};
use proptest::prelude::*;

type Contacts = Vec<(Point3<f64>, Vector3<f64>)>;

fn model(mu: f64, edges: u32, rho: f64) -> FrictionModel {
    FrictionModel {
        mu,
        edges,
        torque_scale: rho,
        centre: Point3::origin(),
    }
}

/// Contacts at the ±x, ±y, ±z poles of the unit sphere, outward normals.
fn poles() -> Contacts {
    let mut c = Vec::new();
    for axis in 0..3 {
        for s in [1.0, -1.0] {
            let mut n = Vector3::zeros();
            n[axis] = s;
            c.push((Point3::from(n), n));
        }
    }
    c
}

/// Two frictionless-useful contacts per face of the cube [−1, 1]³, offset ±0.5 along a
/// tangent axis so that their normal forces have moments about the centre.
fn cube_contacts() -> Contacts {
    let mut c = Vec::new();
    for axis in 0..3 {
        for s in [1.0, -1.0] {
            for off in [0.5, -0.5] {
                let mut n = Vector3::zeros();
                n[axis] = s;
                let mut p = n;
                p[(axis + 1) % 3] = off;
                p[(axis + 2) % 3] = 0.3 * off;
                c.push((Point3::from(p), n));
            }
        }
    }
    c
}

fn eps(c: &Contacts, m: &FrictionModel) -> f64 {
    grasp_quality(c, m).unwrap().epsilon
}

/// The case, ε = 0.4082 (= 1/√6 to the printed digits).
#[test]
fn six_poles_of_unit_sphere_give_one_over_root_six() {
    let q = grasp_quality(&poles(), &model(0.5, 8, 1.0)).unwrap();
    assert!((q.epsilon - 0.4082).abs() < 1e-3, "eps = {}", q.epsilon);
    assert!(q.stable);
}

/// Two antipodal contacts cannot resist a torque about their common axis: the wrenches span
/// at most 5 dimensions, so ε = 0 and the grasp is not stable — without an error.
#[test]
fn two_antipodal_contacts_are_not_stable() {
    let c = vec![
        (Point3::new(1.0, 0.0, 0.0), Vector3::x()),
        (Point3::new(-1.0, 0.0, 0.0), -Vector3::x()),
    ];
    let q = grasp_quality(&c, &model(0.5, 8, 1.0)).unwrap();
    assert_eq!(q.epsilon, 0.0);
    assert!(!q.stable);
}

/// Frictionless point contacts on a sphere all pass through its centre: no torque at all, the
/// hull is 3-D and ε = 0 however many contacts there are.
#[test]
fn frictionless_contacts_on_a_sphere_resist_no_torque() {
    let q = grasp_quality(&poles(), &model(0.0, 8, 1.0)).unwrap();
    assert_eq!(q.epsilon, 0.0);
    assert!(!q.stable);
}

/// All contacts on one side (every normal force has a positive x component... pushing −x):
/// the origin is outside the hull, ε = 0.
#[test]
fn contacts_on_one_side_are_not_stable() {
    let c: Contacts = [
        [1.0, 0.2, 0.0],
        [1.0, -0.2, 0.1],
        [1.0, 0.0, -0.3],
        [0.9, 0.3, 0.3],
    ]
    .iter()
    .map(|p| (Point3::from(Vector3::from(*p)), Vector3::x()))
    .collect();
    assert_eq!(eps(&c, &model(0.5, 8, 1.0)), 0.0);
}

/// As ρ → ∞ the torque coordinates vanish and the hull flattens to 3-D, so ε → 0.
#[test]
fn huge_torque_scale_flattens_the_hull() {
    let small = eps(&poles(), &model(0.5, 8, 1e9));
    assert!(small < 1e-6, "eps = {small}");
    let moderate = eps(&poles(), &model(0.5, 8, 10.0));
    assert!(moderate > small && moderate < eps(&poles(), &model(0.5, 8, 1.0)));
}

/// Fewer than seven wrenches cannot surround the origin in 6-D.
#[test]
fn too_few_wrenches_give_zero() {
    let w = primitive_wrenches(&poles(), &model(0.0, 8, 1.0)).unwrap();
    assert_eq!(w.len(), 6);
    assert_eq!(epsilon_l1(&w).unwrap(), 0.0);
}

/// Bad input is an error naming the contact or parameter, never a panic.
#[test]
fn invalid_input_is_an_error() {
    let mut c = poles();
    c[3].1 = Vector3::zeros();
    let e = grasp_quality(&c, &model(0.5, 8, 1.0)).unwrap_err();
    assert!(e.to_string().contains("contact 3"), "{e}");
    let mut c = poles();
    c[1].0.x = f64::NAN;
    assert!(grasp_quality(&c, &model(0.5, 8, 1.0)).is_err());
    assert!(grasp_quality(&poles(), &model(-1.0, 8, 1.0))
        .unwrap_err()
        .to_string()
        .contains("mu"));
    assert!(grasp_quality(&poles(), &model(0.5, 2, 1.0)).is_err());
    assert!(grasp_quality(&poles(), &model(0.5, 8, 0.0))
        .unwrap_err()
        .to_string()
        .contains("torque_scale"));
}

fn unit_vector() -> impl Strategy<Value = Vector3<f64>> {
    (0.0..std::f64::consts::TAU, -1.0f64..1.0).prop_map(|(phi, z)| {
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

/// Random contacts on a sphere of radius r with outward normals, plus the poles so that most
/// cases are force-closure.
fn sphere_contacts() -> impl Strategy<Value = Contacts> {
    proptest::collection::vec(unit_vector(), 0..6).prop_map(|extra| {
        let mut c = poles();
        c.extend(extra.into_iter().map(|n| (Point3::from(n), n)));
        c
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Rotating every contact and normal by R maps wrench space by the orthogonal
    /// block-diag(R, R), which preserves the hull's distances: ε is invariant. Frictionless
    /// contacts off the face centres of a cube (so they exert torques) make the wrenches an
    /// exact rotation of each other; with friction the cone edges' phase would differ.
    #[test]
    fn epsilon_is_invariant_under_rotation(extra in sphere_contacts(), axis in unit_vector(), angle in -3.0f64..3.0) {
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        let mut c = cube_contacts();
        c.extend(extra.into_iter().skip(6));
        let rc: Contacts = c.iter().map(|(p, n)| (r * p, r * n)).collect();
        let m = model(0.0, 8, 1.0);
        let (a, b) = (eps(&c, &m), eps(&rc, &m));
        prop_assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }

    /// Scaling all contact positions by s about the centre and the torque scale by s leaves
    /// every wrench, hence ε, unchanged; translating contacts and centre together likewise.
    #[test]
    fn epsilon_scales_with_torque_scale(c in sphere_contacts(), s in 0.01f64..100.0, t in proptest::array::uniform3(-5.0f64..5.0)) {
        let shift = Vector3::from(t);
        let sc: Contacts = c.iter().map(|(p, n)| (Point3::from(p.coords * s) + shift, *n)).collect();
        let m1 = model(0.5, 8, 1.0);
        let m2 = FrictionModel { torque_scale: s, centre: Point3::from(shift), ..m1 };
        let (a, b) = (eps(&c, &m1), eps(&sc, &m2));
        prop_assert!((a - b).abs() < 1e-9 * a.max(1.0), "{a} vs {b}");
    }

    /// A larger μ gives a hull that contains the smaller one (the cone axis is the mean of the
    /// edges), and adding a contact only adds points: ε never decreases either way (up to 1e-9:
    /// qhull joggles the points by ~1e-11 relative, `QJ`, instead of merging facets).
    #[test]
    fn epsilon_is_monotone(c in sphere_contacts(), mu in 0.05f64..0.8, dmu in 0.0f64..0.5, n in unit_vector()) {
        let m = model(mu, 8, 1.0);
        let e0 = eps(&c, &m);
        let e_mu = eps(&c, &model(mu + dmu, 8, 1.0));
        prop_assert!(e_mu >= e0 - 1e-9, "mu: {e0} -> {e_mu}");
        let mut more = c.clone();
        more.push((Point3::from(n), n));
        let e_more = eps(&more, &m);
        prop_assert!(e_more >= e0 - 1e-9, "contact: {e0} -> {e_more}");
    }
}

/// The cube contacts above are force-closure even without friction (ε > 0), which is what
/// makes the rotation test meaningful.
#[test]
fn offset_frictionless_cube_contacts_are_stable() {
    assert!(eps(&cube_contacts(), &model(0.0, 8, 1.0)) > 0.01);
}

/// Contacts as a pipeline grasp has them: 4–18 points on an ellipsoid-like blob with outward
/// normals (not all force-closure), so both the ε > 0 and the ε = 0 paths are exercised.
fn grasp_like_contacts() -> impl Strategy<Value = Contacts> {
    proptest::collection::vec((unit_vector(), 0.5f64..1.5, unit_vector()), 4..18).prop_map(|v| {
        v.into_iter()
            .map(|(n, r, tilt)| {
                let p = Point3::from(n * r);
                let normal = (n + 0.3 * tilt).normalize();
                (p, normal)
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The output-sensitive ε (hull of a growing subset, checked against every wrench) equals
    /// the ε of the whole hull of every wrench, for force-closure grasps and others alike.
    #[test]
    fn subset_hull_epsilon_equals_the_whole_hull(c in grasp_like_contacts(), mu in 0.2f64..0.9) {
        let m = model(mu, 8, 1.0);
        let w = primitive_wrenches(&c, &m).unwrap();
        let fast = epsilon_l1(&w).unwrap();
        let whole = epsilon_l1_full_hull(&w).unwrap();
        prop_assert!((fast - whole).abs() < 1e-9, "subset {fast} vs whole hull {whole}");
    }
}

/// The six poles with normals radial: forces in every direction are resisted through the
/// normals, torques only through friction, so the true ε is at most μ (a pure torque about z
/// is resisted by at most μ·|p − c|/ρ = μ). Its independent check: the support of the
/// primitive wrenches in the pure-torque direction (0, 0, 0, 0, 0, 1), max over wrenches of
/// τ_z, bounds ε from above.
#[test]
fn epsilon_below_the_floor_is_not_stable_and_an_independent_bound_agrees() {
    let (contacts, model) = (poles(), model(2e-4, 8, 1.0));
    let q = grasp_quality(&contacts, &model).unwrap();
    // Independent upper bound on ε: the wrenches' support in the pure-torque direction.
    let wrenches = primitive_wrenches(&contacts, &model).unwrap();
    let bound = wrenches
        .iter()
        .map(|w| w[5])
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(bound <= 2e-4 + 1e-12, "support {bound}");
    assert!(bound < EPSILON_FLOOR);
    // The hull reports a positive ε (the origin is inside), but not above the bound.
    assert!(
        q.epsilon > 0.0 && q.epsilon <= bound + 1e-9,
        "ε {}",
        q.epsilon
    );
    assert!(!is_stable(q.epsilon));
    // The pipeline's verdict is the same rule (ε > 0 here, yet not stable).
    assert!(!q.stable);
}

#[test]
fn the_same_contacts_with_real_friction_are_stable() {
    let q = grasp_quality(&poles(), &model(0.5, 8, 1.0)).unwrap();
    assert!(is_stable(q.epsilon), "ε {}", q.epsilon);
}
