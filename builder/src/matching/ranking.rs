//! The whole matching chain for one hand patch against one object: filters, Ds, placements.

use super::dissimilarity::HandCircles;
use super::placement::{choose_roll, patch_rotation, place_hand, Roll};
use super::shape_index_filter::filter_by_shape_index;
use super::symmetry_filter::filter_by_symmetry;
use super::MatchError;
use graspdb_schema::params::MatchingParams;
use graspdb_schema::{HandPlacement, PatchDescriptor, Pose};
use std::cmp::Ordering;

/// The ranked placements of one hand patch on one object, with what each stage removed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MatchOutcome {
    /// Every placement that survived both filters, sorted by Ds (ascending; ties by sample).
    pub placements: Vec<HandPlacement>,
    /// How each placement's roll was chosen, parallel to `placements`.
    pub rolls: Vec<Roll>,
    /// Object patches removed by the QSD filter (|Si_o − Si_h| > ΔS).
    pub pruned_by_shape_index: usize,
    /// QSD survivors removed by the symmetry filter.
    pub pruned_by_symmetry: usize,
    /// Patches whose Ds was computed (the symmetry filter's survivors).
    pub scored: usize,
    /// Patches skipped because a stored value is NaN/infinite or the frame is degenerate;
    /// removed before the filters (non-finite data) or after scoring (degenerate frame).
    pub invalid: usize,
}

/// Matches `hand` (the hand patch descriptor of one preshape, negated normals, hand-root frame)
/// against every descriptor of one object (object frame). `HandPlacement::sample` is the index
/// into `objects`.
///
/// Fails on out-of-range parameters, an unusable hand patch, or an object descriptor with a
/// different M or K (they come from one build, so a mismatch is a configuration error).
/// Object descriptors with non-finite values are skipped and counted in `invalid`.
pub fn match_object(
    hand: &PatchDescriptor,
    objects: &[PatchDescriptor],
    params: &MatchingParams,
) -> Result<MatchOutcome, MatchError> {
    check_parameters(params)?;
    let circles = HandCircles::from_descriptor(hand).map_err(MatchError::HandPatch)?;
    if patch_rotation(hand).is_none()
        || !hand.position.iter().all(|v| v.is_finite())
        || !hand.shape_index.is_finite()
    {
        return Err(MatchError::HandFrame);
    }
    let (m, k) = (circles.circles(), circles.points());

    let mut outcome = MatchOutcome::default();
    let mut candidates = Vec::with_capacity(objects.len());
    for (i, d) in objects.iter().enumerate() {
        if usize::from(d.circles) != m
            || usize::from(d.points) != k
            || d.normal_variation.len() != m * k
        {
            return Err(MatchError::Layout {
                sample: i,
                circles: d.circles,
                points: d.points,
                values: d.normal_variation.len(),
                hand_circles: m,
                hand_points: k,
            });
        }
        if is_finite(d) {
            candidates.push(u32::try_from(i).unwrap_or(u32::MAX));
        } else {
            outcome.invalid += 1;
        }
    }

    let qsd = filter_by_shape_index(
        hand.shape_index,
        objects,
        &candidates,
        params.shape_index_tolerance,
    );
    outcome.pruned_by_shape_index = qsd.pruned;
    let symmetric = filter_by_symmetry(objects, &qsd.kept, params.symmetry_keep);
    outcome.pruned_by_symmetry = symmetric.pruned;

    let mut shifts = vec![0u16; m];
    let mut costs = vec![0.0f64; k];
    let mut scored: Vec<(HandPlacement, Roll)> = Vec::with_capacity(symmetric.kept.len());
    for &sample in &symmetric.kept {
        let Some(object) = objects.get(sample as usize) else {
            continue;
        };
        outcome.scored += 1;
        let ds = circles
            .dissimilarity(&object.normal_variation, &mut shifts)
            .map_err(MatchError::HandPatch)?;
        let principal = !(hand.umbilic || object.umbilic);
        if principal {
            // Only φ = 0 and φ = π are candidates: two shared shifts, not K.
            costs.fill(f64::INFINITY);
            let odd_extra = (!k.is_multiple_of(2)).then_some((k / 2 + 1) % k);
            for i in [0, k / 2].into_iter().chain(odd_extra) {
                if let Some(c) = costs.get_mut(i) {
                    *c = circles
                        .shared_shift_cost(&object.normal_variation, i)
                        .map_err(MatchError::HandPatch)?;
                }
            }
        } else {
            circles
                .shared_shift_costs(&object.normal_variation, &mut costs)
                .map_err(MatchError::HandPatch)?;
        }
        let roll = choose_roll(&costs, principal);
        let Some(pose) = place_hand(hand, object, roll.angle) else {
            outcome.invalid += 1;
            continue;
        };
        scored.push((
            HandPlacement {
                sample,
                pose: Pose::from_isometry(&pose),
                dissimilarity: ds,
                shape_index: object.shape_index,
                symmetry_distance: object.symmetry_distance,
            },
            roll,
        ));
    }
    scored.sort_by(|a, b| by_dissimilarity(&a.0, &b.0));
    (outcome.placements, outcome.rolls) = scored.into_iter().unzip();
    Ok(outcome)
}

/// Ascending Ds, NaN last, ties by sample index.
fn by_dissimilarity(a: &HandPlacement, b: &HandPlacement) -> Ordering {
    let key = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    key(a.dissimilarity)
        .total_cmp(&key(b.dissimilarity))
        .then_with(|| a.sample.cmp(&b.sample))
}

fn is_finite(d: &PatchDescriptor) -> bool {
    d.shape_index.is_finite()
        && !d.symmetry_distance.is_nan()
        && d.position.iter().all(|v| v.is_finite())
        && d.frame.iter().flatten().all(|v| v.is_finite())
        && d.normal_variation.iter().all(|v| v.is_finite())
}

fn check_parameters(params: &MatchingParams) -> Result<(), MatchError> {
    let tol = params.shape_index_tolerance;
    if tol.is_nan() || tol < 0.0 {
        return Err(MatchError::Parameter {
            field: "matching.shape_index_tolerance",
            value: tol,
            reason: "must be ≥ 0",
        });
    }
    let keep = params.symmetry_keep;
    if !(0.0..=1.0).contains(&keep) {
        return Err(MatchError::Parameter {
            field: "matching.symmetry_keep",
            value: keep,
            reason: "must be a fraction in [0, 1]",
        });
    }
    Ok(())
}
