//! Symmetry distance Sd (paper §IV-C, eq. 4).

/// Reusable buffer for [`symmetry_distance`].
#[derive(Debug, Clone, Default)]
pub struct SymmetryScratch {
    reflected: Vec<[f64; 3]>,
    grid: Grid,
}

/// Sd(P) = Σ_{p∈P} min_{q∈γ_yz(P)} ‖p − q‖ + min_{q∈γ_zx(P)} ‖p − q‖ (eq. 4), for points
/// already expressed in the patch frame (λmin, λmax, n) with the centre at the origin, so γ_yz
/// is x → −x and γ_zx is y → −y. In metres, summed over all points.
///
/// Nearest neighbours are exact, found in a uniform (x, y) grid of the reflected set (about
/// two points per cell) by rings of cells around the query, stopped when the unvisited cells
/// are farther than the best distance found: a few cells instead of all |P|.
pub fn symmetry_distance(points: &[[f64; 3]], scratch: &mut SymmetryScratch) -> f64 {
    symmetry_distance_impl(points, 0, scratch)
}

/// [`symmetry_distance`] (the same exact value) for points that are M circles of `k` points
/// each, stored circle after circle, each started at polar angle 0 and running
/// counter-clockwise (as the descriptor's circles are). Each query is first bounded by the
/// reflection of its mirror partner on its own circle (index K/2 − j for x → −x, −j for
/// y → −y, and their neighbours), which is near-optimal on a near-symmetric patch and keeps
/// the exact search short.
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
        scratch.grid.build(&scratch.reflected);
        for (i, p) in points.iter().enumerate() {
            let seed = if k > 0 {
                mirror_bound(&scratch.reflected, k, axis, i, p)
            } else {
                f64::INFINITY
            };
            total += scratch.grid.nearest(p, seed).sqrt();
        }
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
            best = best.min(dist2(p, q));
        }
    }
    best
}

fn dist2(p: &[f64; 3], q: &[f64; 3]) -> f64 {
    let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
    dx * dx + dy * dy + dz * dz
}

/// A uniform grid over the (x, y) bounding box of a point set, about two points per cell,
/// stored as CSR; exact nearest neighbours by rings of cells around the query's cell, stopped
/// when the (x, y) distance to the unvisited cells exceeds the best 3-D distance found.
#[derive(Debug, Clone, Default)]
struct Grid {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<[f64; 3]>,
    slot: Vec<u32>,
}

impl Grid {
    fn build(&mut self, pts: &[[f64; 3]]) {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in pts {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        let g = ((pts.len() as f64 / 2.0).sqrt().ceil() as usize).clamp(1, 64);
        let w = (x1 - x0).max(y1 - y0);
        self.cell = if w > 0.0 && w.is_finite() {
            w / g as f64
        } else {
            1.0
        };
        (self.x0, self.y0) = if x0 <= x1 { (x0, y0) } else { (0.0, 0.0) };
        let cells = |extent: f64| ((extent / self.cell) as usize).min(g) + 1;
        self.nx = cells(x1 - x0);
        self.ny = cells(y1 - y0);
        self.start.clear();
        self.start.resize(self.nx * self.ny + 1, 0);
        self.slot.clear();
        for p in pts {
            let (ix, iy) = self.cell_of(p);
            let c = iy * self.nx + ix;
            self.slot.push(c as u32);
            self.start[c + 1] += 1;
        }
        for c in 0..self.nx * self.ny {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(pts.len(), [0.0; 3]);
        // Fill each cell from its start, using start[c] as the cell's cursor.
        for (p, &c) in pts.iter().zip(&self.slot) {
            let at = &mut self.start[c as usize];
            self.items[*at as usize] = *p;
            *at += 1;
        }
        // The cursors now hold each cell's end: shift back so start[c] is cell c's start.
        for c in (1..=self.nx * self.ny).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    fn cell_of(&self, p: &[f64; 3]) -> (usize, usize) {
        // `as usize` saturates (NaN → 0), then clamp into the grid.
        let ix = (((p[0] - self.x0) / self.cell).max(0.0) as usize).min(self.nx - 1);
        let iy = (((p[1] - self.y0) / self.cell).max(0.0) as usize).min(self.ny - 1);
        (ix, iy)
    }

    /// Squared distance from `p` to its nearest item; `best` is a squared distance already
    /// achieved (or infinity).
    fn nearest(&self, p: &[f64; 3], mut best: f64) -> f64 {
        if self.items.is_empty() {
            return best;
        }
        let (cx, cy) = self.cell_of(p);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        let (cx, cy) = (cx as isize, cy as isize);
        let scan = |ix: isize, iy: isize, best: &mut f64| {
            if ix < 0 || iy < 0 || ix >= nx || iy >= ny {
                return;
            }
            let c = (iy * nx + ix) as usize;
            let (a, b) = (self.start[c] as usize, self.start[c + 1] as usize);
            for q in &self.items[a..b] {
                *best = best.min(dist2(p, q));
            }
        };
        let mut r: isize = 0;
        loop {
            if r == 0 {
                scan(cx, cy, &mut best);
            } else {
                for ix in cx - r..=cx + r {
                    scan(ix, cy - r, &mut best);
                    scan(ix, cy + r, &mut best);
                }
                for iy in cy - r + 1..cy + r {
                    scan(cx - r, iy, &mut best);
                    scan(cx + r, iy, &mut best);
                }
            }
            // The (x, y) distance from p to any cell outside the block visited so far.
            let (bx0, by0, bx1, by1) = (cx - r, cy - r, cx + r, cy + r);
            let mut gap = f64::INFINITY;
            if bx0 > 0 {
                gap = gap.min(p[0] - (self.x0 + bx0 as f64 * self.cell));
            }
            if by0 > 0 {
                gap = gap.min(p[1] - (self.y0 + by0 as f64 * self.cell));
            }
            if bx1 < nx - 1 {
                gap = gap.min(self.x0 + (bx1 + 1) as f64 * self.cell - p[0]);
            }
            if by1 < ny - 1 {
                gap = gap.min(self.y0 + (by1 + 1) as f64 * self.cell - p[1]);
            }
            if gap == f64::INFINITY {
                return best; // the block covers the whole grid
            }
            // Less a hair, so that rounding in the cell assignment can never prune a point.
            let gap = (gap - 1e-9 * self.cell).max(0.0);
            if gap * gap >= best {
                return best;
            }
            r += 1;
        }
    }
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
        fn grid_search_equals_brute_force(pts in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 1..80)) {
            let fast = symmetry_distance(&pts, &mut SymmetryScratch::default());
            let slow = brute(&pts);
            prop_assert!((fast - slow).abs() <= 1e-9 * (1.0 + slow));
        }

        #[test]
        fn seeded_grid_search_equals_brute_force(
            pts in prop::collection::vec(prop::array::uniform3(-1.0f64..1.0), 1..80),
            k in 1usize..20,
        ) {
            let fast = symmetry_distance_circles(&pts, k, &mut SymmetryScratch::default());
            let slow = brute(&pts);
            prop_assert!((fast - slow).abs() <= 1e-9 * (1.0 + slow));
        }
    }

    #[test]
    fn grid_search_equals_brute_force_on_degenerate_sets() {
        let same = vec![[0.01, -0.02, 0.003]; 30];
        let line: Vec<[f64; 3]> = (0..30).map(|i| [0.001 * i as f64, 0.0, 0.0]).collect();
        let column: Vec<[f64; 3]> = (0..30).map(|i| [0.0, 0.002 * i as f64, 1e-3]).collect();
        for pts in [same, line, column, vec![[1.0, 2.0, 3.0]]] {
            let fast = symmetry_distance(&pts, &mut SymmetryScratch::default());
            let slow = brute(&pts);
            assert!(
                (fast - slow).abs() <= 1e-12 * (1.0 + slow),
                "{fast} vs {slow}"
            );
        }
        assert_eq!(symmetry_distance(&[], &mut SymmetryScratch::default()), 0.0);
    }

    #[test]
    fn seeded_grid_search_equals_brute_force_on_shifted_circles() {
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
