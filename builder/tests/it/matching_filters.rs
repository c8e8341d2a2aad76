//! The QSD and symmetry filters remove exactly what their definitions say, on a crafted set,
//! and `match_object` reports those counts.

use graspdb_builder::matching::shape_index_filter::filter_by_shape_index;
use graspdb_builder::matching::symmetry_filter::{filter_by_symmetry, keep_count};
use graspdb_builder::matching::{match_object, MatchError};
use graspdb_schema::params::MatchingParams;
use graspdb_schema::PatchDescriptor;

const M: usize = 2;
const K: usize = 8;

fn patch(vertex: u32, shape_index: f64, symmetry_distance: f64) -> PatchDescriptor {
    PatchDescriptor {
        vertex,
        position: [vertex as f64 * 0.01, 0.0, 0.0],
        frame: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        kappa_min: 0.0,
        kappa_max: 20.0,
        shape_index,
        curvedness: 14.0,
        symmetry_distance,
        umbilic: false,
        circles: M as u16,
        points: K as u16,
        // A value per patch so Ds orders them by vertex distance from the hand's 0.5.
        normal_variation: vec![0.5 + 0.01 * vertex as f32; M * K],
        circle_complete: vec![true; M],
    }
}

/// Twelve patches: shape indices chosen around the hand's Si_h = 0.5 with ΔS = 0.3, so patches
/// 0, 1, 2 (|ΔSi| = 0.5, 0.31, 1.5) must go and the other nine (|ΔSi| ≤ 0.3) stay; symmetry
/// distances make the order of the survivors known.
fn crafted() -> Vec<PatchDescriptor> {
    let si = [
        1.0, 0.19, -1.0, 0.8, 0.2, 0.5, 0.6, 0.4, 0.3, 0.7, 0.55, 0.45,
    ];
    let sd = [0.0, 0.0, 0.0, 9.0, 1.0, 5.0, 2.0, 2.0, 8.0, 7.0, 3.0, 4.0];
    (0..12).map(|i| patch(i as u32, si[i], sd[i])).collect()
}

#[test]
fn qsd_filter_prunes_exactly_the_far_shape_indices() {
    let objects = crafted();
    let all: Vec<u32> = (0..12).collect();
    // 0.8 − 0.5 is 0.30000000000000004 in f64: give ΔS a hair of slack so the boundary case
    // (|ΔSi| = 0.3 exactly in decimal) is inside, as the definition "prune if > ΔS" intends.
    let r = filter_by_shape_index(0.5, &objects, &all, 0.3 + 1e-12);
    assert_eq!(r.pruned, 3);
    assert_eq!(r.kept, vec![3, 4, 5, 6, 7, 8, 9, 10, 11]);
    for &i in &r.kept {
        assert!((objects[i as usize].shape_index - 0.5).abs() <= 0.3 + 1e-12);
    }
}

#[test]
fn symmetry_filter_keeps_the_most_symmetric_third_with_deterministic_ties() {
    let objects = crafted();
    let survivors = vec![3, 4, 5, 6, 7, 8, 9, 10, 11];
    // 9 survivors, 1/3 ⇒ 3 kept: Sd 1.0 (patch 4), then the tie 2.0 (patches 6 and 7).
    let r = filter_by_symmetry(&objects, &survivors, 1.0 / 3.0);
    assert_eq!(r.kept, vec![4, 6, 7]);
    assert_eq!(r.pruned, 6);
    // Shuffled input gives the same set.
    let shuffled = vec![11, 7, 3, 9, 6, 4, 10, 8, 5];
    assert_eq!(
        filter_by_symmetry(&objects, &shuffled, 1.0 / 3.0).kept,
        r.kept
    );
    // 4/9 of 9 = 4: the tie at Sd = 3.0 does not exist, next is patch 10.
    let r = filter_by_symmetry(&objects, &survivors, 4.0 / 9.0);
    assert_eq!(r.kept, vec![4, 6, 7, 10]);
    // A tie straddling the cut: keep 2 of {Sd 1, 2, 2}: the lower index (6) wins.
    let r = filter_by_symmetry(&objects, &[7, 6, 4], 2.0 / 3.0);
    assert_eq!(r.kept, vec![4, 6]);
    assert_eq!(keep_count(9, 1.0 / 3.0), 3);
    assert_eq!(keep_count(10, 1.0 / 3.0), 4);
}

#[test]
fn match_object_reports_the_filter_counts_and_sorts_by_ds() {
    let objects = crafted();
    let mut hand = patch(0, 0.5, 0.0);
    hand.normal_variation = vec![0.5; M * K];
    let params = MatchingParams {
        shape_index_tolerance: 0.3 + 1e-12,
        symmetry_keep: 1.0 / 3.0,
        top_candidates: 50,
    };
    let out = match_object(&hand, &objects, &params).unwrap();
    assert_eq!(out.pruned_by_shape_index, 3);
    assert_eq!(out.pruned_by_symmetry, 6);
    assert_eq!(out.scored, 3);
    assert_eq!(out.invalid, 0);
    let samples: Vec<u32> = out.placements.iter().map(|p| p.sample).collect();
    assert_eq!(samples, vec![4, 6, 7]);
    for p in &out.placements {
        // Every value differs from the hand's by 0.01·vertex: Ds = M·K·(0.01·v)².
        let v = p.sample;
        let offset = (0.5f32 + 0.01f32 * v as f32) as f64 - 0.5;
        let expected = (M * K) as f64 * offset * offset;
        assert!((p.dissimilarity - expected).abs() < 1e-12);
        assert!((p.pose.quaternion_norm() - 1.0).abs() < 1e-12);
        assert_eq!(p.shape_index, objects[p.sample as usize].shape_index);
    }
    // ΔS = 2 keeps all 12, 1/3 keeps 4.
    let wide = MatchingParams {
        shape_index_tolerance: 2.0,
        ..params.clone()
    };
    let out = match_object(&hand, &objects, &wide).unwrap();
    assert_eq!(
        (
            out.pruned_by_shape_index,
            out.pruned_by_symmetry,
            out.scored
        ),
        (0, 8, 4)
    );
}

#[test]
fn broken_inputs_give_errors_or_are_skipped() {
    let mut objects = crafted();
    let hand = patch(0, 0.5, 0.0);
    let params = MatchingParams::default();
    objects[5].normal_variation[3] = f32::NAN;
    objects[6].shape_index = f64::NAN;
    let out = match_object(&hand, &objects, &params).unwrap();
    assert_eq!(out.invalid, 2);
    assert!(out
        .placements
        .iter()
        .all(|p| p.sample != 5 && p.sample != 6));

    objects[7].points = 9;
    assert!(matches!(
        match_object(&hand, &objects, &params),
        Err(MatchError::Layout { sample: 7, .. })
    ));
    let bad = MatchingParams {
        symmetry_keep: 1.5,
        ..MatchingParams::default()
    };
    assert!(matches!(
        match_object(&hand, &crafted(), &bad),
        Err(MatchError::Parameter { .. })
    ));
    let mut bad_hand = hand.clone();
    bad_hand.frame[2] = [0.0; 3];
    assert_eq!(
        match_object(&bad_hand, &crafted(), &params),
        Err(MatchError::HandFrame)
    );
}
