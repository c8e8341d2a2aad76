//! A triangle-mesh part fitted with one to three superellipsoids: one least-squares fit per
//! principal-axis start, the best kept by volume IoU; when that is below the split threshold,
//! the mesh is cut into 2, then 3, slabs along its principal axis and each slab fitted alike.

use super::link_geometry::{PreparedPart, SplitMix};
use super::split::PrincipalFrame;
use super::superellipsoid_fit::{fit_superellipsoid, principal_axis_guesses};
use super::FitOptions;
use crate::hand::superellipsoid::PosedSuperellipsoid;
use graspdb_schema::hand::Superellipsoid;
use nalgebra::{Point3, Vector3};

/// Fewest surface points a slab needs to be fitted on its own.
const MIN_SLAB_POINTS: usize = 24;
/// The sampling box around the mesh is this much larger than its extent on each side.
const BOX_MARGIN: f64 = 0.1;

/// The bodies for one mesh part (link frame) with the IoU estimated on the selection samples.
#[derive(Debug, Clone)]
pub(crate) struct MeshFit {
    pub bodies: Vec<Superellipsoid>,
    pub iou: f64,
    pub slabs: usize,
}

/// Fits `part` (a mesh; its triangles are in the link frame). `None` when it has no area.
pub(crate) fn fit_mesh_part(
    part: &PreparedPart,
    opts: &FitOptions,
    rng: &mut SplitMix,
) -> Option<MeshFit> {
    let areas: Vec<f64> = part
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| part.positions.get(i as usize).copied());
            match (a, b, c) {
                (Some(a), Some(b), Some(c)) => 0.5 * (b - a).cross(&(c - a)).norm(),
                _ => 0.0,
            }
        })
        .collect();
    let points: Vec<Point3<f64>> = super::link_geometry::sample_triangles(
        &areas,
        opts.fit_points * opts.max_bodies.max(1),
        rng,
        |i, u, v| {
            let t = part.triangles[i];
            let p = |k: usize| part.positions[t[k] as usize];
            p(0) + (p(1) - p(0)) * u + (p(2) - p(0)) * v
        },
    );
    let frame = PrincipalFrame::of(&points)?;
    // Selection samples: uniform in the principal box, each with its inside flag.
    let margin: Vec<f64> = (0..3)
        .map(|k| BOX_MARGIN * (frame.hi[k] - frame.lo[k]).max(1e-6))
        .collect();
    let samples: Vec<(Point3<f64>, bool)> = (0..opts.selection_samples)
        .map(|_| {
            let q = Vector3::from_fn(|k, _| {
                let lo = frame.lo[k] - margin[k];
                let hi = frame.hi[k] + margin[k];
                lo + (hi - lo) * rng.next_f64()
            });
            let p = frame.point(&q);
            (p, part.contains(&p))
        })
        .collect();

    let mut best: Option<MeshFit> = None;
    for k in 1..=opts.max_bodies.max(1) {
        let mut bodies = Vec::with_capacity(k);
        for slab in 0..k {
            let pts: Vec<Point3<f64>> = points
                .iter()
                .filter(|p| frame.slab(p, k) == slab)
                .copied()
                .take(opts.fit_points)
                .collect();
            if pts.len() < MIN_SLAB_POINTS {
                break;
            }
            let target: Vec<(Point3<f64>, bool)> = samples
                .iter()
                .filter(|(p, _)| frame.slab(p, k) == slab)
                .copied()
                .collect();
            let fitted = principal_axis_guesses(&pts, [1.0, 1.0])
                .iter()
                .map(|g| fit_superellipsoid(&pts, g, &opts.lsq).to_schema())
                .map(|b| {
                    let iou = iou_on(&target, std::slice::from_ref(&b));
                    (iou, b)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((_, b)) = fitted {
                bodies.push(b);
            }
        }
        if bodies.len() != k {
            break;
        }
        let iou = iou_on(&samples, &bodies);
        let better = best.as_ref().is_none_or(|b| iou > b.iou);
        if better {
            best = Some(MeshFit {
                bodies,
                iou,
                slabs: k,
            });
        }
        if iou >= opts.split_below_iou {
            break;
        }
    }
    best
}

/// IoU of the union of `bodies` against the flagged samples.
fn iou_on(samples: &[(Point3<f64>, bool)], bodies: &[Superellipsoid]) -> f64 {
    let posed: Vec<PosedSuperellipsoid> = bodies
        .iter()
        // Fitted bodies always carry valid poses; one that did not would simply not count.
        .filter_map(|b| Some(PosedSuperellipsoid::new(b, &b.pose.to_isometry()?)))
        .collect();
    let (mut both, mut either) = (0usize, 0usize);
    for (p, inside) in samples {
        let f = posed.iter().any(|b| b.contains(p));
        both += usize::from(*inside && f);
        either += usize::from(*inside || f);
    }
    if either == 0 {
        0.0
    } else {
        both as f64 / either as f64
    }
}
