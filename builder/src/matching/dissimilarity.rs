//! The normal-variation dissimilarity Ds of two patches (paper §IV-D, eq. 5).
//!
//! Ds = Σ_m min_i Σ_k (n_{h,m,k}·n_h − n_{o,m,(k+i) mod K}·n_o)², each circle rotated to its own
//! best cyclic shift. This is the inner loop of every build, so the hand side is prepared once
//! ([`HandCircles`]): its values are widened to `f64` and every circle is stored twice in a row,
//! which turns every shifted comparison into two contiguous slices of equal length (no modulo,
//! no allocation per pair). Sums are kept in `f64`: the squared difference of two `f32` values is
//! exact in `f64`, so Ds(a, a) is exactly 0 and cyclic shifts of the input change Ds only by the
//! rounding of a 50-term `f64` sum.

use graspdb_schema::PatchDescriptor;

/// Circles up to this many points are widened to `f64` on the stack once per pair.
const STACK_POINTS: usize = 256;

/// Errors from preparing or comparing circle data. Each names the value at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DissimilarityError {
    /// M or K is zero.
    #[error("descriptor layout: {circles} circles × {points} points: both must be positive")]
    EmptyLayout { circles: usize, points: usize },
    /// The normal-variation array does not hold M·K values.
    #[error("{what}: normal_variation holds {found} values, expected {circles} circles × {points} points")]
    Length {
        what: &'static str,
        found: usize,
        circles: usize,
        points: usize,
    },
    /// The output buffer for the per-circle shifts is not M long.
    #[error("shift buffer holds {found} entries, expected one per circle ({circles})")]
    ShiftBuffer { found: usize, circles: usize },
    /// A normal-variation value is NaN or infinite.
    #[error("{what}: normal_variation[{index}] is not finite")]
    NonFinite { what: &'static str, index: usize },
}

/// The hand patch's circles, prepared once per preshape for fast comparison.
///
/// Invariant: `doubled.len() == circles · 2 · points`; circle `m` occupies
/// `doubled[m·2K .. (m+1)·2K]` and holds its K values twice in a row.
#[derive(Debug, Clone, PartialEq)]
pub struct HandCircles {
    circles: usize,
    points: usize,
    doubled: Vec<f64>,
}

impl HandCircles {
    /// Prepares M circles of K values each, row-major by circle (the layout of
    /// `PatchDescriptor::normal_variation`). Accepts `f32` (stored descriptors) or `f64`
    /// (values recomputed from the full-precision circles).
    pub fn new<T: Copy + Into<f64>>(
        values: &[T],
        circles: usize,
        points: usize,
    ) -> Result<HandCircles, DissimilarityError> {
        check_layout("hand patch", values, circles, points)?;
        let mut doubled = Vec::with_capacity(circles * 2 * points);
        for circle in values.chunks_exact(points) {
            doubled.extend(circle.iter().map(|&v| v.into()));
            doubled.extend(circle.iter().map(|&v| v.into()));
        }
        Ok(HandCircles {
            circles,
            points,
            doubled,
        })
    }

    /// Prepares the circles of a (hand) descriptor.
    pub fn from_descriptor(hand: &PatchDescriptor) -> Result<HandCircles, DissimilarityError> {
        HandCircles::new(
            &hand.normal_variation,
            usize::from(hand.circles),
            usize::from(hand.points),
        )
    }

    /// M, the number of circles.
    pub fn circles(&self) -> usize {
        self.circles
    }

    /// K, the number of points per circle.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Ds (eq. 5) against an object patch's normal variation (`M·K` values, row-major by circle),
    /// writing each circle's best shift `i` (object point `(k+i) mod K` matched to hand point
    /// `k`) into `shifts`. Ties between shifts go to the smallest `i`.
    ///
    /// Non-finite object values are not checked here (the caller validates stored descriptors
    /// once); they yield a NaN or infinite Ds.
    pub fn dissimilarity<T: Copy + Into<f64>>(
        &self,
        object: &[T],
        shifts: &mut [u16],
    ) -> Result<f64, DissimilarityError> {
        self.check_object(object)?;
        if shifts.len() != self.circles {
            return Err(DissimilarityError::ShiftBuffer {
                found: shifts.len(),
                circles: self.circles,
            });
        }
        let k = self.points;
        let mut total = 0.0;
        let mut wide = [0.0f64; STACK_POINTS];
        for ((hand, obj), shift) in self
            .doubled
            .chunks_exact(2 * k)
            .zip(object.chunks_exact(k))
            .zip(shifts.iter_mut())
        {
            // Widen the object circle once, not once per shift.
            let widened = k <= STACK_POINTS;
            if widened {
                for (w, &o) in wide.iter_mut().zip(obj) {
                    *w = o.into();
                }
            }
            let mut best = f64::INFINITY;
            let mut best_shift = 0usize;
            for i in 0..k {
                let window = &hand[k - i..2 * k - i];
                let cost = if widened {
                    window_cost(window, &wide[..k])
                } else {
                    window_cost(window, obj)
                };
                // `<` keeps the smallest shift on ties; a NaN cost never replaces the best.
                if cost < best {
                    best = cost;
                    best_shift = i;
                }
            }
            if !best.is_finite() {
                // Every shift was NaN/inf: propagate, so the caller sees an invalid Ds.
                best = window_cost(&hand[k..2 * k], obj);
            }
            total += best;
            *shift = u16::try_from(best_shift).unwrap_or(u16::MAX);
        }
        Ok(total)
    }

    /// Ds without reporting the shifts (allocates nothing for M ≤ 64).
    pub fn dissimilarity_only<T: Copy + Into<f64>>(
        &self,
        object: &[T],
    ) -> Result<f64, DissimilarityError> {
        let mut small = [0u16; 64];
        if self.circles <= small.len() {
            self.dissimilarity(object, &mut small[..self.circles])
        } else {
            let mut shifts = vec![0u16; self.circles];
            self.dissimilarity(object, &mut shifts)
        }
    }

    /// The cost of one shift shared by all circles, for every shift: `costs[i] =
    /// Σ_m Σ_k (h_{m,k} − o_{m,(k+i) mod K})²` (the single-rotation form of Sun et al.'s point
    /// fingerprint that eq. 5 relaxes). Used to choose a placement's roll about the normal.
    pub fn shared_shift_costs<T: Copy + Into<f64>>(
        &self,
        object: &[T],
        costs: &mut [f64],
    ) -> Result<(), DissimilarityError> {
        self.check_object(object)?;
        let k = self.points;
        if costs.len() != k {
            return Err(DissimilarityError::ShiftBuffer {
                found: costs.len(),
                circles: k,
            });
        }
        costs.fill(0.0);
        for (hand, obj) in self.doubled.chunks_exact(2 * k).zip(object.chunks_exact(k)) {
            for (i, c) in costs.iter_mut().enumerate() {
                *c += window_cost(&hand[k - i..2 * k - i], obj);
            }
        }
        Ok(())
    }

    /// The shared-shift cost of one shift `i` only (see [`HandCircles::shared_shift_costs`]);
    /// `i` is taken modulo K.
    pub fn shared_shift_cost<T: Copy + Into<f64>>(
        &self,
        object: &[T],
        i: usize,
    ) -> Result<f64, DissimilarityError> {
        self.check_object(object)?;
        let k = self.points;
        let i = i % k;
        Ok(self
            .doubled
            .chunks_exact(2 * k)
            .zip(object.chunks_exact(k))
            .map(|(hand, obj)| window_cost(&hand[k - i..2 * k - i], obj))
            .sum())
    }

    fn check_object<T>(&self, object: &[T]) -> Result<(), DissimilarityError> {
        if object.len() != self.circles * self.points {
            return Err(DissimilarityError::Length {
                what: "object patch",
                found: object.len(),
                circles: self.circles,
                points: self.points,
            });
        }
        Ok(())
    }
}

/// Σ_j (hand[j] − object[j])² over two slices of equal length, with four independent `f64`
/// accumulators so the compiler can vectorise it (float addition is not reassociated for us).
#[inline]
fn window_cost<T: Copy + Into<f64>>(hand: &[f64], object: &[T]) -> f64 {
    let mut acc = [0.0f64; 4];
    let mut h4 = hand.chunks_exact(4);
    let mut o4 = object.chunks_exact(4);
    for (h, o) in (&mut h4).zip(&mut o4) {
        for lane in 0..4 {
            let d = h[lane] - o[lane].into();
            acc[lane] += d * d;
        }
    }
    let mut tail = 0.0;
    for (h, o) in h4.remainder().iter().zip(o4.remainder()) {
        let d = h - (*o).into();
        tail += d * d;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn check_layout<T: Copy + Into<f64>>(
    what: &'static str,
    values: &[T],
    circles: usize,
    points: usize,
) -> Result<(), DissimilarityError> {
    if circles == 0 || points == 0 {
        return Err(DissimilarityError::EmptyLayout { circles, points });
    }
    if values.len() != circles * points {
        return Err(DissimilarityError::Length {
            what,
            found: values.len(),
            circles,
            points,
        });
    }
    if let Some(index) = values.iter().position(|&v| !v.into().is_finite()) {
        return Err(DissimilarityError::NonFinite { what, index });
    }
    Ok(())
}

/// Ds of eq. 5 written literally with the modulo, in `f64`: the reference the fast path is
/// tested against, and a convenience for one-off comparisons.
pub fn dissimilarity_reference(hand: &[f64], object: &[f64], circles: usize, points: usize) -> f64 {
    let mut total = 0.0;
    for m in 0..circles {
        let mut best = f64::INFINITY;
        for i in 0..points {
            let mut s = 0.0;
            for k in 0..points {
                let d = hand[m * points + k] - object[m * points + (k + i) % points];
                s += d * d;
            }
            best = best.min(s);
        }
        total += best;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn constant_circles_give_the_squared_offset() {
        // Every shift costs K·(a − b)², so Ds = M·K·(a − b)².
        let hand = vec![0.25f32; 3 * 10];
        let object = vec![-0.5f32; 3 * 10];
        let h = HandCircles::new(&hand, 3, 10).unwrap();
        let ds = h.dissimilarity_only(&object).unwrap();
        assert!((ds - 30.0 * 0.75 * 0.75).abs() < 1e-12);
    }

    #[test]
    fn recovers_a_known_rotation_of_each_circle() {
        // Circle m is cos(θ + m) sampled at K points; the object rotates circle m by s_m points.
        let (m, k) = (4usize, 36usize);
        let shifts_applied = [0usize, 5, 17, 35];
        let value = |c: usize, j: usize| ((TAU * j as f64 / k as f64) + c as f64).cos();
        let hand: Vec<f64> = (0..m)
            .flat_map(|c| (0..k).map(move |j| value(c, j)))
            .collect();
        // object[(j + s) mod K] = hand[j]  ⇒  object[j] = hand[(j − s) mod K].
        let object: Vec<f64> = (0..m)
            .flat_map(|c| (0..k).map(move |j| value(c, (j + k - shifts_applied[c]) % k)))
            .collect();
        let h = HandCircles::new(&hand, m, k).unwrap();
        let mut shifts = vec![0u16; m];
        let ds = h.dissimilarity(&object, &mut shifts).unwrap();
        assert!(ds.abs() < 1e-20, "Ds = {ds}");
        let found: Vec<usize> = shifts.iter().map(|&s| s as usize).collect();
        assert_eq!(found, shifts_applied);
    }

    #[test]
    fn matches_the_literal_formula() {
        let (m, k) = (3usize, 7usize);
        let hand: Vec<f64> = (0..m * k).map(|i| ((i * 37 % 11) as f64) / 11.0).collect();
        let object: Vec<f64> = (0..m * k).map(|i| ((i * 13 % 17) as f64) / 17.0).collect();
        let h = HandCircles::new(&hand, m, k).unwrap();
        let fast = h.dissimilarity_only(&object).unwrap();
        let slow = dissimilarity_reference(&hand, &object, m, k);
        assert!((fast - slow).abs() < 1e-12);
    }

    #[test]
    fn rejects_bad_layouts() {
        assert!(matches!(
            HandCircles::new(&[0.0f32; 5], 2, 3),
            Err(DissimilarityError::Length { found: 5, .. })
        ));
        assert!(matches!(
            HandCircles::new::<f32>(&[], 0, 3),
            Err(DissimilarityError::EmptyLayout { .. })
        ));
        assert!(matches!(
            HandCircles::new(&[0.0, f64::NAN], 1, 2),
            Err(DissimilarityError::NonFinite { index: 1, .. })
        ));
        let h = HandCircles::new(&[0.0f32; 6], 2, 3).unwrap();
        assert!(h.dissimilarity_only(&[0.0f32; 5]).is_err());
        assert!(h.dissimilarity(&[0.0f32; 6], &mut [0u16; 1]).is_err());
    }

    #[test]
    fn shared_costs_sum_the_circles() {
        let (m, k) = (2usize, 5usize);
        let hand: Vec<f64> = (0..m * k).map(|i| i as f64).collect();
        let object: Vec<f64> = (0..m * k).map(|i| (i * 3 % 7) as f64).collect();
        let h = HandCircles::new(&hand, m, k).unwrap();
        let mut costs = vec![0.0; k];
        h.shared_shift_costs(&object, &mut costs).unwrap();
        for (i, c) in costs.iter().enumerate() {
            let mut expected = 0.0;
            for c_ in 0..m {
                for j in 0..k {
                    let d = hand[c_ * k + j] - object[c_ * k + (j + i) % k];
                    expected += d * d;
                }
            }
            assert!((c - expected).abs() < 1e-9);
        }
    }
}
