//! Hand–object contacts (paper §V-B): object surface points within the contact distance
//! (radial distance; default 1 mm, where the hand touches; the paper's rule is 6 mm) of any
//! hand body, clustered per link so the wrench hull stays small.
//!
//! Clustering: per link, k-means (k = `per_link`, capped by the number of points) on the
//! contact points, seeded deterministically by farthest-point from the first point, a few
//! Lloyd iterations. Each cluster is represented by its member closest to the cluster mean,
//! with that point's object normal — an actual surface point, so the reported contact is on
//! the object and its normal is the object's.

use crate::collision::{body_contacts, HandBody, ObjectModel};
use graspdb_schema::grasp::Contact;
use nalgebra::{Point3, Vector3};

const LLOYD_ITERATIONS: usize = 6;

/// Clustered contacts of the posed hand `bodies` (object frame), sorted by link.
pub fn hand_contacts(
    object: &ObjectModel,
    bodies: &[HandBody],
    distance: f64,
    per_link: usize,
) -> Vec<Contact> {
    let mut by_link: std::collections::BTreeMap<u16, Vec<u32>> = Default::default();
    for b in bodies {
        body_contacts(object, b, distance, by_link.entry(b.link).or_default());
    }
    let mut out = Vec::new();
    for (link, mut idx) in by_link {
        idx.sort_unstable();
        idx.dedup();
        if idx.is_empty() {
            continue;
        }
        let pts: Vec<Point3<f64>> = idx.iter().map(|&i| object.points[i as usize]).collect();
        for rep in kmeans_representatives(&pts, per_link.max(1)) {
            let i = idx[rep] as usize;
            let p = object.points[i];
            let n: Vector3<f64> = object.normals[i];
            out.push(Contact {
                point: [p.x, p.y, p.z],
                normal: [n.x, n.y, n.z],
                link,
            });
        }
    }
    out
}

/// Indices (into `pts`) of the representatives of at most `k` clusters.
fn kmeans_representatives(pts: &[Point3<f64>], k: usize) -> Vec<usize> {
    let k = k.min(pts.len());
    if k == 0 {
        return Vec::new();
    }
    // Farthest-point seeding from the first point.
    let (centres, assign) = crate::kmeans::cluster(pts, 0, k, LLOYD_ITERATIONS);
    // The member closest to each non-empty cluster's mean.
    let mut reps: Vec<Option<(usize, f64)>> = vec![None; centres.len()];
    for (i, p) in pts.iter().enumerate() {
        let c = assign[i];
        let d = (p - centres[c]).norm_squared();
        if reps[c].is_none_or(|(_, best)| d < best) {
            reps[c] = Some((i, d));
        }
    }
    reps.into_iter().flatten().map(|(i, _)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_separated_blobs_give_their_centres() {
        let mut pts = Vec::new();
        for i in 0..5 {
            pts.push(Point3::new(i as f64 * 0.001, 0.0, 0.0));
            pts.push(Point3::new(1.0 + i as f64 * 0.001, 0.0, 0.0));
        }
        let mut reps: Vec<f64> = kmeans_representatives(&pts, 2)
            .iter()
            .map(|&i| pts[i].x)
            .collect();
        reps.sort_by(f64::total_cmp);
        assert_eq!(reps, vec![0.002, 1.002]);
        assert_eq!(kmeans_representatives(&pts, 20).len(), 10);
        assert!(kmeans_representatives(&[], 3).is_empty());
    }
}
