//! The L∞ Ferrari–Canny ε (hull of the Minkowski sum of the contacts' primitive wrench sets):
//! against its definition computed by brute force (every combination of one primitive wrench
//! per contact), the exact identity CH(A ⊕ A) = 2·CH(A) (duplicating every contact doubles
//! ε∞, while ε1 is unchanged), the zero cases, and the size cap.

use graspdb_builder::budget::MemoryBudget;
use graspdb_builder::stability::{
    epsilon_l1, epsilon_linf, grasp_quality, grasp_quality_within, primitive_wrenches,
    FrictionModel, QualityMetric, Wrench,
};
use nalgebra::{Point3, Vector3};

fn poles() -> Vec<(Point3<f64>, Vector3<f64>)> {
    let axes = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ];
    axes.iter().map(|a| (Point3::from(*a), *a)).collect()
}

fn model(edges: u32) -> FrictionModel {
    FrictionModel {
        mu: 0.5,
        edges,
        torque_scale: 1.0,
        centre: Point3::origin(),
    }
}

fn sets(contacts: &[(Point3<f64>, Vector3<f64>)], m: &FrictionModel) -> Vec<Vec<Wrench>> {
    let w = primitive_wrenches(contacts, m).unwrap();
    w.chunks(m.edges as usize).map(<[_]>::to_vec).collect()
}

#[test]
fn linf_matches_the_brute_force_minkowski_sum() {
    let m = model(4);
    let s = sets(&poles(), &m);
    // Every one of the 4⁶ sums of one primitive wrench per contact.
    let mut all: Vec<Wrench> = vec![[0.0; 6]];
    for set in &s {
        let mut next = Vec::new();
        for a in &all {
            for b in set {
                next.push(std::array::from_fn(|k| a[k] + b[k]));
            }
        }
        all = next;
    }
    assert_eq!(all.len(), 4096);
    let brute = epsilon_l1(&all).unwrap();
    let incremental = epsilon_linf(&s).unwrap();
    assert!(brute > 0.0);
    // Both hulls are joggled by qhull (QJ), independently: agreement to 1e-6 relative.
    assert!(
        (brute - incremental).abs() < 1e-6 * brute,
        "brute {brute}, incremental {incremental}"
    );
}

#[test]
fn linf_duplicated_contacts_double_epsilon_and_l1_does_not_change() {
    // Four contacts towards the vertices of a regular tetrahedron, with three-edge cones,
    // keep the Minkowski sums small (at most 3⁸ before hull reduction).
    let m = model(3);
    let once: Vec<_> = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ]
    .iter()
    .map(|v| {
        let n = Vector3::from(*v).normalize();
        (Point3::from(n), n)
    })
    .collect();
    let twice: Vec<_> = once.iter().chain(once.iter()).copied().collect();
    let e1 = grasp_quality_within(&once, &m, QualityMetric::Linf, &MemoryBudget::default())
        .unwrap()
        .epsilon;
    let e2 = grasp_quality_within(&twice, &m, QualityMetric::Linf, &MemoryBudget::default())
        .unwrap()
        .epsilon;
    assert!(e1 > 0.0);
    assert!((e2 - 2.0 * e1).abs() < 1e-6 * e1, "{e1} → {e2}");
    let l1_once = grasp_quality(&once, &m).unwrap().epsilon;
    let l1_twice = grasp_quality(&twice, &m).unwrap().epsilon;
    assert!(l1_once > 0.0);
    assert!((l1_once - l1_twice).abs() < 1e-9);
}

#[test]
fn linf_is_zero_without_force_closure() {
    let m = model(4);
    let pair = &poles()[..2];
    let q = grasp_quality_within(pair, &m, QualityMetric::Linf, &MemoryBudget::default()).unwrap();
    assert_eq!(q.epsilon, 0.0);
    assert!(!q.stable);
    assert_eq!(
        grasp_quality_within(&[], &m, QualityMetric::Linf, &MemoryBudget::default())
            .unwrap()
            .epsilon,
        0.0
    );
    // One contact: every sum pushes inward along its normal, the origin is outside.
    assert_eq!(
        grasp_quality_within(
            &poles()[..1],
            &m,
            QualityMetric::Linf,
            &MemoryBudget::default()
        )
        .unwrap()
        .epsilon,
        0.0
    );
}

#[test]
fn linf_refuses_a_minkowski_sum_beyond_the_cap() {
    // 32-edge cones: 32³ = 32 768 sums at the third step, above the cap.
    let e = grasp_quality_within(
        &poles(),
        &model(32),
        QualityMetric::Linf,
        &MemoryBudget::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("Minkowski"), "{e}");
}
