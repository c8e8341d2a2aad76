//! A triangle-mesh part fitted with one to [`FitOptions::max_bodies`] superellipsoids. For
//! k = 1, 2, … bodies, two candidates: the mesh cut into k equal slabs along its principal
//! axis, each slab fitted by least squares to its surface points (one fit per principal-axis
//! start, the best kept by volume IoU); and k bodies from a k-means partition of the inside
//! of the mesh ([`refine::kmeans_bodies`]). A candidate short of the target IoU
//! ([`FitOptions::split_below_iou`]) is refined jointly against the volume samples
//! ([`refine::refine_bodies`]). The first body count that reaches the target ends the search;
//! otherwise the best candidate is kept, and one more body must add [`MORE_BODIES_GAIN`].

use super::link_geometry::{PreparedPart, SplitMix};
use super::split::PrincipalFrame;
use super::superellipsoid_fit::{fit_superellipsoid, principal_axis_guesses};
use super::{refine, FitOptions};
use crate::hand::superellipsoid::PosedSuperellipsoid;
use graspdb_schema::hand::Superellipsoid;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// Fewest surface points a slab needs to be fitted on its own.
const MIN_SLAB_POINTS: usize = 24;
/// The sampling box around the mesh is this much larger than its extent on each side: a
/// body that grows out of the box is not seen by the samples, so the margin must hold what
/// a poor candidate overshoots.
const BOX_MARGIN: f64 = 0.25;
/// Most equal slabs tried along the principal axis.
const MAX_SLABS: usize = 3;
/// IoU (on the selection samples) that one more body must add to be kept.
const MORE_BODIES_GAIN: f64 = 0.005;

/// The bodies for one mesh part (link frame) with the IoU estimated on the selection samples.
#[derive(Debug, Clone)]
pub(crate) struct MeshFit {
    pub bodies: Vec<Superellipsoid>,
    pub iou: f64,
    /// How the bodies were made, for the fit report.
    pub method: String,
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
                rng.uniform(frame.lo[k] - margin[k], frame.hi[k] + margin[k])
            });
            let p = frame.point(&q);
            (p, part.contains(&p))
        })
        .collect();

    let box_volume: f64 = (0..3)
        .map(|k| frame.hi[k] - frame.lo[k] + 2.0 * margin[k])
        .product();
    let size = (0..3)
        .map(|k| (frame.hi[k] - frame.lo[k]).powi(2))
        .sum::<f64>()
        .sqrt()
        .max(1e-6);
    // The refinement fits one half of the samples (fewer samples, a faster refinement);
    // candidates are compared on all of them, so that the half they were not fitted to keeps
    // a refined candidate's IoU honest and the comparison has the full sample count.
    let fit_half: Vec<(Point3<f64>, bool)> = samples.iter().step_by(2).copied().collect();
    let inside: Vec<Point3<f64>> = samples
        .iter()
        .filter(|(_, inside)| *inside)
        .map(|(p, _)| *p)
        .collect();

    // Candidates by body count: equal slabs along the principal axis fitted to the surface,
    // and a k-means partition of the inside; each refined against the volume samples when it
    // is short of the target. More bodies are kept only when they clearly help.
    let mut best: Option<MeshFit> = None;
    for k in 1..=opts.max_bodies.max(1) {
        let mut candidates: Vec<(String, Vec<Superellipsoid>)> = Vec::new();
        // Equal slabs stop helping beyond three: a link that needs more is not a bar.
        let slabs = if k <= MAX_SLABS {
            slab_bodies(&points, &samples, &frame, k, opts)
        } else {
            None
        };
        if let Some(bodies) = slabs {
            let name = if k == 1 {
                "mesh".to_string()
            } else {
                format!("mesh split in {k}")
            };
            candidates.push((name, bodies));
        }
        if k > 1 {
            if let Some(bodies) = refine::kmeans_bodies(&inside, k, &frame) {
                candidates.push((format!("mesh in {k} k-means cells"), bodies));
            }
            // Greedy growth: the best fit so far and one body where it misses most.
            if let Some(prev) = best.as_ref().filter(|b| b.bodies.len() + 1 == k) {
                let posed: Vec<PosedSuperellipsoid> = prev
                    .bodies
                    .iter()
                    .filter_map(|b| Some(PosedSuperellipsoid::new(b, &b.pose.to_isometry()?)))
                    .collect();
                let uncovered: Vec<Point3<f64>> = inside
                    .iter()
                    .filter(|p| !posed.iter().any(|b| b.contains(p)))
                    .copied()
                    .collect();
                if let Some(extra) = refine::body_for_uncovered(&uncovered, &frame) {
                    let mut bodies = prev.bodies.clone();
                    bodies.push(extra);
                    candidates.push((format!("mesh in {k} bodies grown one by one"), bodies));
                }
            }
        }
        // Refine the candidates in parallel (each is independent and deterministic).
        let done: Vec<(String, Vec<Superellipsoid>, f64)> = candidates
            .into_par_iter()
            .map(|(mut method, bodies)| {
                let iou = volume_iou(&samples, box_volume, &bodies, opts.seed);
                if iou >= opts.split_below_iou || opts.refine_iterations == 0 {
                    return (method, bodies, iou);
                }
                let refined =
                    refine::refine_bodies(&bodies, &fit_half, size, opts.refine_iterations);
                let r_iou = volume_iou(&samples, box_volume, &refined, opts.seed);
                if r_iou > iou {
                    method.push_str(", refined");
                    (method, refined, r_iou)
                } else {
                    (method, bodies, iou)
                }
            })
            .collect();
        for (method, bodies, iou) in done {
            let gain = match &best {
                Some(b) if bodies.len() > b.bodies.len() => MORE_BODIES_GAIN,
                _ => 0.0,
            };
            if best.as_ref().is_none_or(|b| iou > b.iou + gain) {
                best = Some(MeshFit {
                    bodies,
                    iou,
                    method,
                });
            }
        }
        if best.as_ref().is_some_and(|b| b.iou >= opts.split_below_iou) {
            break;
        }
    }
    best
}

/// `k` bodies, one per equal slab along the principal axis, each the best of the
/// principal-axis least-squares fits of its surface points (by IoU on its samples); `None`
/// when a slab has too few points.
fn slab_bodies(
    points: &[Point3<f64>],
    samples: &[(Point3<f64>, bool)],
    frame: &PrincipalFrame,
    k: usize,
    opts: &FitOptions,
) -> Option<Vec<Superellipsoid>> {
    let mut bodies = Vec::with_capacity(k);
    for slab in 0..k {
        let pts: Vec<Point3<f64>> = points
            .iter()
            .filter(|p| frame.slab(p, k) == slab)
            .copied()
            .take(opts.fit_points)
            .collect();
        if pts.len() < MIN_SLAB_POINTS {
            return None;
        }
        let target: Vec<(Point3<f64>, bool)> = samples
            .iter()
            .filter(|(p, _)| frame.slab(p, k) == slab)
            .copied()
            .collect();
        let (_, b) = principal_axis_guesses(&pts, [1.0, 1.0])
            .iter()
            .map(|g| fit_superellipsoid(&pts, g, &opts.lsq).to_schema())
            .map(|b| (refine::sample_iou(&target, std::slice::from_ref(&b)), b))
            .max_by(|a, b| a.0.total_cmp(&b.0))?;
        bodies.push(b);
    }
    Some(bodies)
}

/// Uniform points drawn in the bodies' box to measure the volume of their union.
const UNION_SAMPLES: usize = 6000;

/// The volume IoU of `bodies` against the part, |A ∩ B| / (|A| + |B| − |A ∩ B|): |A| and
/// |A ∩ B| from the flagged samples (uniform in a box of `box_volume` that holds the part),
/// |B| by sampling the bodies' own bounding box, so that a body reaching out of the sampled
/// box still counts in full.
fn volume_iou(
    samples: &[(Point3<f64>, bool)],
    box_volume: f64,
    bodies: &[Superellipsoid],
    seed: u64,
) -> f64 {
    let posed: Vec<PosedSuperellipsoid> = bodies
        .iter()
        // Fitted bodies always carry valid poses; one that did not would simply not count.
        .filter_map(|b| Some(PosedSuperellipsoid::new(b, &b.pose.to_isometry()?)))
        .collect();
    let Some((lo, hi)) = posed
        .iter()
        .map(PosedSuperellipsoid::aabb)
        .reduce(|(a, b), (c, d)| (a.inf(&c), b.sup(&d)))
    else {
        return 0.0;
    };
    if samples.is_empty() {
        return 0.0;
    }
    let n = samples.len() as f64;
    let (mut a, mut both) = (0usize, 0usize);
    for (p, inside) in samples {
        if *inside {
            a += 1;
            both += usize::from(posed.iter().any(|b| b.contains(p)));
        }
    }
    let mut rng = SplitMix::new(seed);
    let mut hits = 0usize;
    for _ in 0..UNION_SAMPLES {
        let p = rng.in_box(&lo, &hi);
        hits += usize::from(posed.iter().any(|b| b.contains(&p)));
    }
    let union_volume = (hi - lo).iter().product::<f64>() * hits as f64 / UNION_SAMPLES as f64;
    let (va, vi) = (box_volume * a as f64 / n, box_volume * both as f64 / n);
    let denom = va + union_volume - vi;
    if denom > 0.0 {
        (vi / denom).clamp(0.0, 1.0)
    } else {
        0.0
    }
}
