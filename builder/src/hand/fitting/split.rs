//! The principal frame of a point set and its division into equal slabs along the principal
//! axis: a link whose single superellipsoid fits poorly is fitted again piece by piece, one
//! body per slab (at most three).

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// Centroid, principal axes (columns, largest variance first, right-handed) and the extent of
/// the points along each axis.
#[derive(Debug, Clone, PartialEq)]
pub struct PrincipalFrame {
    pub centre: Point3<f64>,
    pub axes: Matrix3<f64>,
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl PrincipalFrame {
    /// The frame of `points`; `None` when there are none.
    pub fn of(points: &[Point3<f64>]) -> Option<PrincipalFrame> {
        if points.is_empty() {
            return None;
        }
        let n = points.len() as f64;
        let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let mut cov = Matrix3::zeros();
        for p in points {
            let d = p.coords - c;
            cov += d * d.transpose();
        }
        let eig = SymmetricEigen::new(cov / n);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let x: Vector3<f64> = eig.eigenvectors.column(order[0]).into_owned();
        let y: Vector3<f64> = eig.eigenvectors.column(order[1]).into_owned();
        let axes = Matrix3::from_columns(&[x, y, x.cross(&y)]);
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            let q = axes.transpose() * (p.coords - c);
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        Some(PrincipalFrame {
            centre: Point3::from(c),
            axes,
            lo,
            hi,
        })
    }

    /// Coordinates of `p` in the frame.
    pub fn coords(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.axes.transpose() * (p - self.centre)
    }

    /// The point of frame coordinates `q`.
    pub fn point(&self, q: &Vector3<f64>) -> Point3<f64> {
        self.centre + self.axes * q
    }

    /// Which of `k` equal slabs along the principal axis holds `p` (ends clamped).
    pub fn slab(&self, p: &Point3<f64>, k: usize) -> usize {
        let len = (self.hi[0] - self.lo[0]).max(f64::MIN_POSITIVE);
        let t = (self.coords(p).x - self.lo[0]) / len;
        ((t * k as f64).floor().max(0.0) as usize).min(k.saturating_sub(1))
    }
}
