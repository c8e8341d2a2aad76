//! The symmetry filter (paper §IV-C): of the patches that survived the QSD filter, keep the most
//! symmetric fraction (default one third), ranked by the symmetry distance Sd (eq. 4).

use super::shape_index_filter::FilterResult;
use graspdb_schema::PatchDescriptor;
use std::cmp::Ordering;

/// How many of `survivors` patches the filter keeps: ⌈fraction · survivors⌉, clamped to
/// `0..=survivors`. Rounding up means a non-empty set never loses every patch for
/// `fraction > 0` (the paper keeps "one third" without saying how it rounds).
/// A fraction outside [0, 1] is clamped; NaN keeps nothing.
pub fn keep_count(survivors: usize, fraction: f64) -> usize {
    if fraction.is_nan() || fraction <= 0.0 {
        return 0;
    }
    let f = fraction.min(1.0);
    // The small slack keeps 1/3 · 3 from rounding up to 2 through representation error.
    let want = (f * survivors as f64 - 1e-9).ceil();
    if want <= 0.0 {
        0
    } else {
        (want as usize).min(survivors)
    }
}

/// Orders two patches for the filter: smaller Sd first, a NaN Sd after every number, and equal
/// Sd by ascending index, so the kept set is deterministic whatever the input order.
fn by_symmetry(a: (f64, u32), b: (f64, u32)) -> Ordering {
    let key = |sd: f64| if sd.is_nan() { f64::INFINITY } else { sd };
    key(a.0).total_cmp(&key(b.0)).then_with(|| a.1.cmp(&b.1))
}

/// Keeps the [`keep_count`] most symmetric of `candidates` (indices into `objects`; any
/// out-of-range index is dropped and counted as pruned). `kept` is in ascending index order.
pub fn filter_by_symmetry(
    objects: &[PatchDescriptor],
    candidates: &[u32],
    fraction: f64,
) -> FilterResult {
    let mut ranked: Vec<(f64, u32)> = candidates
        .iter()
        .filter_map(|&i| objects.get(i as usize).map(|d| (d.symmetry_distance, i)))
        .collect();
    ranked.sort_by(|&a, &b| by_symmetry(a, b));
    ranked.truncate(keep_count(ranked.len(), fraction));
    let mut kept: Vec<u32> = ranked.into_iter().map(|(_, i)| i).collect();
    kept.sort_unstable();
    FilterResult::of(candidates.len(), kept)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keep_count_rounds_up() {
        assert_eq!(keep_count(0, 1.0 / 3.0), 0);
        assert_eq!(keep_count(1, 1.0 / 3.0), 1);
        assert_eq!(keep_count(3, 1.0 / 3.0), 1);
        assert_eq!(keep_count(4, 1.0 / 3.0), 2);
        assert_eq!(keep_count(300, 1.0 / 3.0), 100);
        assert_eq!(keep_count(301, 1.0 / 3.0), 101);
        assert_eq!(keep_count(10, 0.0), 0);
        assert_eq!(keep_count(10, 2.0), 10);
        assert_eq!(keep_count(10, f64::NAN), 0);
    }
}
