//! The QSD filter (paper §IV-B): an object patch is pruned when |Si_o − Si_h| > ΔS.
//!
//! The shape index alone separates convex from concave patches, which the normal-variation
//! measure (eq. 5) cannot; hence it runs first.

use graspdb_schema::PatchDescriptor;

/// What a filter kept and how many it removed.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FilterResult {
    /// Indices (into the object's descriptor list) that survive, in ascending order.
    pub kept: Vec<u32>,
    /// How many of the candidates the filter removed.
    pub pruned: usize,
}

impl FilterResult {
    /// The survivors `kept` out of `candidates` candidates; the rest were pruned.
    pub fn of(candidates: usize, kept: Vec<u32>) -> Self {
        FilterResult {
            pruned: candidates - kept.len(),
            kept,
        }
    }
}

/// True when an object patch with shape index `object_si` survives against the hand's
/// `hand_si` with tolerance ΔS = `tolerance` (§IV-B: pruned iff |Si_o − Si_h| > ΔS).
///
/// A NaN shape index never survives, so a broken descriptor cannot reach the ranking.
pub fn passes_shape_index(object_si: f64, hand_si: f64, tolerance: f64) -> bool {
    (object_si - hand_si).abs() <= tolerance
}

/// Applies the QSD filter to `candidates` (indices into `objects`; out-of-range indices are
/// counted as pruned). `kept` preserves the order of `candidates`.
pub fn filter_by_shape_index(
    hand_si: f64,
    objects: &[PatchDescriptor],
    candidates: &[u32],
    tolerance: f64,
) -> FilterResult {
    let kept: Vec<u32> = candidates
        .iter()
        .copied()
        .filter(|&i| {
            objects
                .get(i as usize)
                .is_some_and(|d| passes_shape_index(d.shape_index, hand_si, tolerance))
        })
        .collect();
    FilterResult::of(candidates.len(), kept)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_is_inclusive_and_nan_is_pruned() {
        assert!(passes_shape_index(0.8, 0.5, 0.3 + 1e-12));
        assert!(passes_shape_index(0.2, 0.5, 0.3 + 1e-12));
        assert!(!passes_shape_index(0.81, 0.5, 0.3));
        assert!(!passes_shape_index(f64::NAN, 0.5, 0.3));
        assert!(passes_shape_index(-1.0, 1.0, f64::INFINITY));
    }
}
