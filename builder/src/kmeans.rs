//! k-means on points: farthest-point seeding, then Lloyd iterations. One implementation for
//! the contact clusters of the stability stage and the cells of the hand-body fit.

use nalgebra::{Point3, Vector3};

/// Clusters `pts` around at most `k` centres: farthest-point seeds from `pts[first]` (fewer
/// than `k` when every remaining point coincides with a centre), then `iterations` Lloyd
/// steps. Returns the centres and each point's cluster (all 0 when `iterations` is 0).
/// `first` must index `pts`.
pub fn cluster(
    pts: &[Point3<f64>],
    first: usize,
    k: usize,
    iterations: usize,
) -> (Vec<Point3<f64>>, Vec<usize>) {
    let mut centres = vec![pts[first]];
    let mut dist: Vec<f64> = pts
        .iter()
        .map(|p| (p - pts[first]).norm_squared())
        .collect();
    while centres.len() < k {
        let (far, d) =
            dist.iter().enumerate().fold(
                (0, -1.0),
                |acc, (i, &d)| if d > acc.1 { (i, d) } else { acc },
            );
        if d <= 0.0 {
            break; // all remaining points coincide with a centre
        }
        centres.push(pts[far]);
        for (i, p) in pts.iter().enumerate() {
            dist[i] = dist[i].min((p - pts[far]).norm_squared());
        }
    }
    let mut assign = vec![0usize; pts.len()];
    for _ in 0..iterations {
        for (a, p) in assign.iter_mut().zip(pts) {
            *a = nearest(&centres, p);
        }
        let mut sum = vec![Vector3::zeros(); centres.len()];
        let mut count = vec![0usize; centres.len()];
        for (a, p) in assign.iter().zip(pts) {
            sum[*a] += p.coords;
            count[*a] += 1;
        }
        for c in 0..centres.len() {
            if count[c] > 0 {
                centres[c] = Point3::from(sum[c] / count[c] as f64);
            }
        }
    }
    (centres, assign)
}

/// Index of the centre nearest to `p` (the first of equals).
fn nearest(centres: &[Point3<f64>], p: &Point3<f64>) -> usize {
    let mut best = (0, f64::INFINITY);
    for (c, q) in centres.iter().enumerate() {
        let d = (p - q).norm_squared();
        if d < best.1 {
            best = (c, d);
        }
    }
    best.0
}
