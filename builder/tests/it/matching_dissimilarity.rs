//! Ds (eq. 5) invariants: non-negative, zero on itself, symmetric in its arguments, unchanged by
//! independent cyclic shifts of the input circles, and equal to the literal formula.

use graspdb_builder::matching::dissimilarity::{dissimilarity_reference, HandCircles};
use proptest::prelude::*;

fn circles_strategy() -> impl Strategy<Value = (usize, usize, Vec<f64>, Vec<f64>)> {
    (1usize..6, 2usize..40).prop_flat_map(|(m, k)| {
        (
            Just(m),
            Just(k),
            prop::collection::vec(-1.0f64..1.0, m * k),
            prop::collection::vec(-1.0f64..1.0, m * k),
        )
    })
}

/// Rotates circle `c` of `values` so that new[j] = old[(j + s_c) mod K].
fn rotate(values: &[f64], k: usize, shifts: &[usize]) -> Vec<f64> {
    values
        .chunks_exact(k)
        .zip(shifts)
        .flat_map(|(circle, &s)| (0..k).map(move |j| circle[(j + s) % k]))
        .collect()
}

fn ds(h: &[f64], o: &[f64], m: usize, k: usize) -> f64 {
    HandCircles::new(h, m, k)
        .unwrap()
        .dissimilarity_only(o)
        .unwrap()
}

proptest! {
    #[test]
    fn ds_invariants((m, k, a, b) in circles_strategy(), seed in any::<u64>()) {
        let d = ds(&a, &b, m, k);
        prop_assert!(d >= 0.0);
        prop_assert_eq!(ds(&a, &a, m, k), 0.0);
        // Symmetric: swapping hand and object only renames the shift i → K − i.
        prop_assert!((d - ds(&b, &a, m, k)).abs() <= 1e-12 * (1.0 + d));
        prop_assert!((d - dissimilarity_reference(&a, &b, m, k)).abs() <= 1e-12 * (1.0 + d));
        // Independent cyclic shifts of either input's circles leave Ds unchanged.
        let shifts: Vec<usize> = (0..m).map(|c| (seed.rotate_left(7 * c as u32) as usize) % k).collect();
        let b_rot = rotate(&b, k, &shifts);
        let a_rot = rotate(&a, k, &shifts.iter().rev().copied().collect::<Vec<_>>());
        prop_assert!((d - ds(&a, &b_rot, m, k)).abs() <= 1e-9);
        prop_assert!((d - ds(&a_rot, &b, m, k)).abs() <= 1e-9);
        prop_assert_eq!(ds(&a, &rotate(&a, k, &shifts), m, k), 0.0);
    }

    #[test]
    fn best_shifts_realise_ds((m, k, a, b) in circles_strategy()) {
        let h = HandCircles::new(&a, m, k).unwrap();
        let mut shifts = vec![0u16; m];
        let d = h.dissimilarity(&b, &mut shifts).unwrap();
        let mut recomputed = 0.0;
        for c in 0..m {
            let i = shifts[c] as usize;
            prop_assert!(i < k);
            for j in 0..k {
                let e = a[c * k + j] - b[c * k + (j + i) % k];
                recomputed += e * e;
            }
        }
        prop_assert!((d - recomputed).abs() <= 1e-12 * (1.0 + d));
    }

    #[test]
    fn f32_inputs_agree_with_f64((m, k, a, b) in circles_strategy()) {
        let a32: Vec<f32> = a.iter().map(|&v| v as f32).collect();
        let b32: Vec<f32> = b.iter().map(|&v| v as f32).collect();
        let a64: Vec<f64> = a32.iter().map(|&v| v as f64).collect();
        let b64: Vec<f64> = b32.iter().map(|&v| v as f64).collect();
        let fast = HandCircles::new(&a32, m, k).unwrap().dissimilarity_only(&b32).unwrap();
        prop_assert!((fast - dissimilarity_reference(&a64, &b64, m, k)).abs() <= 1e-12 * (1.0 + fast));
    }
}
