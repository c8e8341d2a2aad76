//! How well a link's superellipsoids stand for its collision geometry: the volume IoU,
//! estimated by uniform sampling of a box around both, and the largest distance from the
//! collision surface to the fitted surface.

use super::link_geometry::{aabb_of, PreparedLink, SplitMix};
use super::FitOptions;
use crate::hand::superellipsoid::PosedSuperellipsoid;
use graspdb_schema::hand::Superellipsoid;
use nalgebra::Point3;
use serde::Serialize;

/// The fit of one link.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// |geometry ∩ fit| / |geometry ∪ fit|, estimated from `iou_samples` uniform points.
    pub volume_iou: f64,
    /// Largest distance (m) from a point of the collision surface to the fitted surface, over
    /// `surface_samples` area-weighted points. Jaklič's radial distance: exact for spheres and
    /// an upper bound of the Euclidean distance outside the bodies.
    pub max_surface_distance: f64,
    /// Number of superellipsoids.
    pub bodies: usize,
    /// How each collision part was turned into bodies ("sphere", "box", "cylinder",
    /// "capsule", "mesh", "mesh split in 2", ...).
    pub methods: Vec<String>,
    pub iou_samples: usize,
    pub surface_samples: usize,
}

impl FitReport {
    /// Measures `bodies` (posed in the link frame) against the link's geometry, with the sample
    /// counts of `opts`; `methods` says how each part was fitted.
    pub(crate) fn measure(
        link: &PreparedLink,
        bodies: &[Superellipsoid],
        methods: Vec<String>,
        opts: &FitOptions,
        rng: &mut SplitMix,
    ) -> FitReport {
        let fit = Fit {
            link,
            posed: bodies
                .iter()
                // Fitted bodies always carry valid poses; one that did not would simply not
                // count.
                .filter_map(|b| Some(PosedSuperellipsoid::new(b, &b.pose.to_isometry()?)))
                .collect(),
        };
        FitReport {
            volume_iou: fit.volume_iou(opts.iou_samples, rng),
            max_surface_distance: fit.max_surface_distance(opts.surface_samples, rng),
            bodies: bodies.len(),
            methods,
            iou_samples: opts.iou_samples,
            surface_samples: opts.surface_samples,
        }
    }
}

/// A link's geometry and the bodies fitted to it, posed.
struct Fit<'a> {
    link: &'a PreparedLink,
    posed: Vec<PosedSuperellipsoid>,
}

impl Fit<'_> {
    /// Volume IoU of the bodies against the geometry: `n` points drawn uniformly in the box
    /// that holds both.
    fn volume_iou(&self, n: usize, rng: &mut SplitMix) -> f64 {
        let (link, posed) = (self.link, &self.posed);
        let mut corners: Vec<Point3<f64>> = Vec::new();
        if let Some((lo, hi)) = link.aabb() {
            corners.extend([lo, hi]);
        }
        for p in posed {
            let (lo, hi) = p.aabb();
            corners.extend([lo, hi]);
        }
        let Some((lo, hi)) = aabb_of(corners.iter()) else {
            return 0.0;
        };
        let (mut both, mut either) = (0usize, 0usize);
        for _ in 0..n {
            let p = rng.in_box(&lo, &hi);
            let g = link.contains(&p);
            let f = posed.iter().any(|b| b.contains(&p));
            both += usize::from(g && f);
            either += usize::from(g || f);
        }
        if either == 0 {
            0.0
        } else {
            both as f64 / either as f64
        }
    }

    /// Largest radial distance from `n` points of the collision surface to the union of the
    /// bodies. A point outside every body counts its smallest distance; a point inside counts
    /// its depth in the body it is deepest in. Surface points of one part buried inside another
    /// part are not on the link's surface and are skipped.
    fn max_surface_distance(&self, n: usize, rng: &mut SplitMix) -> f64 {
        let (link, posed) = (self.link, &self.posed);
        let mut worst: f64 = 0.0;
        for (part, p) in link.surface_samples(n, rng) {
            let buried = link
                .parts
                .iter()
                .enumerate()
                .any(|(k, other)| k != part && other.contains(&p));
            if buried {
                continue;
            }
            let d: Vec<f64> = posed.iter().map(|b| b.radial_distance(&p)).collect();
            let outside = d.iter().copied().fold(f64::INFINITY, f64::min);
            let dist = if outside >= 0.0 { outside } else { -outside };
            if dist.is_finite() {
                worst = worst.max(dist);
            }
        }
        worst
    }
}
