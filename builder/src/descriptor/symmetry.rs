//! Symmetry distance Sd (paper §IV-C, eq. 4).

/// Reusable buffer for [`symmetry_distance`].
#[derive(Debug, Clone, Default)]
pub struct SymmetryScratch {
    reflected: Vec<[f64; 3]>,
    sorted: Vec<[f64; 3]>,
}

/// Sd(P) = Σ_{p∈P} min_{q∈γ_yz(P)} ‖p − q‖ + min_{q∈γ_zx(P)} ‖p − q‖ (eq. 4), for points
/// already expressed in the patch frame (λmin, λmax, n) with the centre at the origin, so γ_yz
/// is x → −x and γ_zx is y → −y. In metres, summed over all points.
///
/// Nearest neighbours are exact, found by sweeping the reflected set sorted along one axis
/// outwards from the query until the axis gap exceeds the best distance: on circle points this
/// visits a thin slab (tens of points) instead of all |P| (see notes/geodesic.md for figures).
pub fn symmetry_distance(points: &[[f64; 3]], scratch: &mut SymmetryScratch) -> f64 {
    symmetry_distance_impl(points, 0, scratch)
}

/// [`symmetry_distance`] (the same exact value) for points that are M circles of `k` points
/// each, stored circle after circle, each started at polar angle 0 and running
/// counter-clockwise (as the descriptor's circles are). Each query is first bounded by the
/// reflection of its mirror partner on its own circle (index K/2 − j for x → −x, −j for
/// y → −y, and their neighbours), which is near-optimal on a near-symmetric patch and keeps
/// the exact sweep short (on the paper's elephant it cut the single-thread descriptor CPU time
/// by about a fifth; see notes/descr.md).
pub fn symmetry_distance_circles(
    points: &[[f64; 3]],
    k: usize,
    scratch: &mut SymmetryScratch,
) -> f64 {
    symmetry_distance_impl(points, k, scratch)
}

fn symmetry_distance_impl(points: &[[f64; 3]], k: usize, scratch: &mut SymmetryScratch) -> f64 {
    let mut total = 0.0;
    for axis in 0..2 {
        scratch.reflected.clear();
        scratch.reflected.extend(points.iter().map(|p| {
            let mut q = *p;
            q[axis] = -q[axis];
            q
        }));
        // Sweep along the other tangent axis: reflection leaves it unchanged, so a point's own
        // reflection sits at the same coordinate and seeds a good first bound.
        let sweep = 1 - axis;
        let mut sorted = std::mem::take(&mut scratch.sorted);
        sorted.clear();
        sorted.extend_from_slice(&scratch.reflected);
        sorted.sort_unstable_by(|a, b| a[sweep].total_cmp(&b[sweep]));
        for (i, p) in points.iter().enumerate() {
            let seed = if k > 0 {
                mirror_bound(&scratch.reflected, k, axis, i, p)
            } else {
                f64::INFINITY
            };
            total += nearest(&sorted, sweep, p, seed).sqrt();
        }
        scratch.sorted = sorted;
    }
    total
}

/// The smallest squared distance from `p` (point `i`, on circle i / k) to the reflections of
/// its mirror partner on the same circle and that partner's two neighbours.
fn mirror_bound(reflected: &[[f64; 3]], k: usize, axis: usize, i: usize, p: &[f64; 3]) -> f64 {
    let (circle, j) = (i / k, i % k);
    // x → −x maps polar angle θ to π − θ; y → −y maps it to −θ.
    let partner = if axis == 0 {
        (k / 2 + k - j) % k
    } else {
        (k - j) % k
    };
    let mut best = f64::INFINITY;
    for d in [k - 1, 0, 1] {
        if let Some(q) = reflected.get(circle * k + (partner + d) % k) {
            let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
            best = best.min(dx * dx + dy * dy + dz * dz);
        }
    }
    best
}

/// Squared distance from `p` to its nearest neighbour in `set` (sorted by coordinate `axis`).
/// `best` is an upper bound already achieved (squared), or infinity.
fn nearest(set: &[[f64; 3]], axis: usize, p: &[f64; 3], mut best: f64) -> f64 {
    let dist2 = |q: &[f64; 3]| {
        let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
        dx * dx + dy * dy + dz * dz
    };
    let start = set.partition_point(|q| q[axis] < p[axis]);
    let (mut lo, mut hi) = (start, start);
    let (mut lo_open, mut hi_open) = (true, true);
    while lo_open || hi_open {
        if hi_open {
            match set.get(hi) {
                Some(q) if (q[axis] - p[axis]).powi(2) < best => {
                    best = best.min(dist2(q));
                    hi += 1;
                }
                _ => hi_open = false,
            }
        }
        if lo_open {
            match lo.checked_sub(1).and_then(|i| set.get(i)) {
                Some(q) if (q[axis] - p[axis]).powi(2) < best => {
                    best = best.min(dist2(q));
                    lo -= 1;
                }
                _ => lo_open = false,
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(points: &[[f64; 3]]) -> f64 {
        let mut total = 0.0;
        for axis in 0..2 {
            for p in points {
                let mut best = f64::INFINITY;
                for q in points {
                    let mut r = *q;
                    r[axis] = -r[axis];
                    let d = ((p[0] - r[0]).powi(2) + (p[1] - r[1]).powi(2) + (p[2] - r[2]).powi(2))
                        .sqrt();
                    best = best.min(d);
                }
                total += best;
            }
        }
        total
    }

    #[test]
    fn symmetric_set_has_zero_distance() {
        let pts: Vec<[f64; 3]> = (0..40)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 40.0;
                [0.01 * t.cos(), 0.02 * t.sin(), 0.003 * t.cos().powi(2)]
            })
            .collect();
        assert!(symmetry_distance(&pts, &mut SymmetryScratch::default()) < 1e-12);
    }

    proptest! {
        #[test]
        fn sweep_equals_brute_force(pts in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 1..80)) {
            let fast = symmetry_distance(&pts, &mut SymmetryScratch::default());
            let slow = brute(&pts);
            prop_assert!((fast - slow).abs() <= 1e-9 * (1.0 + slow));
        }

        #[test]
        fn seeded_sweep_equals_brute_force(
            pts in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 1..80),
            k in 1usize..20,
        ) {
            let fast = symmetry_distance_circles(&pts, k, &mut SymmetryScratch::default());
            let slow = brute(&pts);
            prop_assert!((fast - slow).abs() <= 1e-9 * (1.0 + slow));
        }
    }

    #[test]
    fn seeded_sweep_equals_brute_force_on_shifted_circles() {
        // M = 8 circles of K = 50 points, off-centre and tilted: an asymmetric patch.
        let (m, k) = (8, 50);
        let pts: Vec<[f64; 3]> = (0..m * k)
            .map(|i| {
                let r = 0.00375 * (1 + i / k) as f64;
                let t = std::f64::consts::TAU * (i % k) as f64 / k as f64;
                [
                    0.2 * r + r * t.cos(),
                    r * 0.7 * t.sin(),
                    0.1 * r * t.sin().powi(3),
                ]
            })
            .collect();
        let fast = symmetry_distance_circles(&pts, k, &mut SymmetryScratch::default());
        let slow = brute(&pts);
        assert!(slow > 1e-3);
        assert!(
            (fast - slow).abs() <= 1e-12 * (1.0 + slow),
            "{fast} vs {slow}"
        );
    }
}
