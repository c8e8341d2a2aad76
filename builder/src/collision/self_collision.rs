//! Self-collision of a hand: how deep two of its bodies overlap, and the deepest overlap among
//! the link pairs that must stay apart (design.md, hand model: bodies of links that no joint
//! joins never overlap, except pairs the hand file allows).
//!
//! Depth of a pair is the penetration depth of the two convex superellipsoids, the length of
//! the shortest translation that separates them: GJK finds whether they intersect, EPA the
//! direction, both on the closed-form support maps of [`super::SuperellipsoidShape`] (exact
//! shapes, no tessellation), and the overlap along that direction bounds the depth from
//! above. Every point of one body lies at most the depth inside the other, so a sampled check
//! of the inside-outside function can only find less.
//!
//! The broad phase sorts the bodies' axis-aligned boxes by their lower x and sweeps
//! (sort-and-sweep), so a hand of n bodies costs O(n log n) plus the pairs whose boxes meet,
//! not n² narrow-phase tests.

use super::convert::vector_to_parry;
use super::HandBody;
use graspdb_schema::hand::HandModel;
use nalgebra::{Isometry3, Point3};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query::epa::EPA;
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::SupportMap;

/// Which link pairs of a hand must stay apart: every pair of distinct links that no joint
/// joins directly and that the hand file does not list in `self_collision.allow`.
#[derive(Debug, Clone, PartialEq)]
pub struct SelfCollisionPairs {
    links: usize,
    /// Row-major `links × links`, symmetric.
    checked: Vec<bool>,
}

impl SelfCollisionPairs {
    /// The pairs of `model`. Unknown names (a model that was not validated) are ignored.
    pub fn new(model: &HandModel) -> SelfCollisionPairs {
        let n = model.links.len();
        let mut checked = vec![true; n * n];
        let mut exempt = |a: Option<usize>, b: Option<usize>| {
            if let (Some(a), Some(b)) = (a, b) {
                checked[a * n + b] = false;
                checked[b * n + a] = false;
            }
        };
        for l in 0..n {
            exempt(Some(l), Some(l));
        }
        for j in &model.joints {
            exempt(model.link_index(&j.parent), model.link_index(&j.child));
        }
        for p in &model.self_collision.allow {
            exempt(model.link_index(&p.links[0]), model.link_index(&p.links[1]));
        }
        SelfCollisionPairs { links: n, checked }
    }

    /// True when links `a` and `b` must not overlap.
    pub fn checked(&self, a: u16, b: u16) -> bool {
        let (a, b) = (usize::from(a), usize::from(b));
        a < self.links && b < self.links && self.checked[a * self.links + b]
    }
}

/// The deepest overlap found between two bodies of checked links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SelfOverlap {
    /// Penetration depth (m).
    pub depth: f64,
    /// The two links, lower index first.
    pub links: (u16, u16),
}

fn parry_pose(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        vector_to_parry(&iso.translation.vector),
        Rotation::from_xyzw(q.i, q.j, q.k, q.w).normalize(),
    )
}

/// Penetration depth of two posed bodies (same frame): the shortest separating translation,
/// 0 when they are apart or only touch.
///
/// EPA gives a separating direction n; the depth reported is the bodies' overlap along n
/// computed from their exact support points, (s_a(n) − s_b(−n))·n, which is at least the
/// true depth for any n and equal to it along the true one. EPA on smooth support maps can
/// stop on a wrong face when GJK's first direction is exactly the line of centres (two
/// spheres then give a normal across the line), so it is run from two first directions and
/// the smaller overlap kept: still an upper bound, so a check against it is conservative.
/// When EPA fails from both, the smaller body's smallest semi-axis is returned (never a
/// silent 0).
pub fn body_pair_depth(a: &HandBody, b: &HandBody) -> f64 {
    let reach = a.shape.bounding_radius() + b.shape.bounding_radius();
    let gap = a.pose.translation.vector - b.pose.translation.vector;
    if gap.norm_squared() >= reach * reach {
        return 0.0;
    }
    let pos12 = parry_pose(&(a.pose.inverse() * b.pose));
    let firsts = [
        pos12.translation.try_normalize().unwrap_or(Vector::X),
        Vector::new(0.48, -0.6, 0.64),
    ];
    let mut best = f64::INFINITY;
    for dir in firsts {
        let mut simplex = VoronoiSimplex::new();
        simplex.reset(CsoPoint::from_shapes(&pos12, &a.shape, &b.shape, dir));
        match gjk::closest_points(&pos12, &a.shape, &b.shape, 0.0, true, &mut simplex) {
            GJKResult::Intersection => {}
            // Separated or touching: GJK's verdict is reliable.
            _ => return 0.0,
        }
        let Some((_, _, n)) = EPA::new().closest_points(&pos12, &a.shape, &b.shape, &simplex)
        else {
            continue;
        };
        let s1 = a.shape.local_support_point(n);
        let s2 = pos12.transform_point(b.shape.local_support_point(pos12.rotation.inverse() * -n));
        best = best.min((s1 - s2).dot(n).max(0.0));
    }
    if best.is_finite() {
        return best;
    }
    let smallest =
        |s: &super::SuperellipsoidShape| s.semi_axes.iter().copied().fold(f64::INFINITY, f64::min);
    smallest(&a.shape).min(smallest(&b.shape))
}

/// The deepest overlap between bodies of checked link pairs, `None` when no pair overlaps.
/// With `moving`, only pairs with at least one body on a marked link are tested (what a
/// joint's motion can change). Stops as soon as a depth exceeds `stop_above`.
pub fn deepest_self_overlap(
    bodies: &[HandBody],
    pairs: &SelfCollisionPairs,
    moving: Option<&[bool]>,
    stop_above: f64,
) -> Option<SelfOverlap> {
    let marked = |l: u16| moving.is_none_or(|m| m.get(usize::from(l)).copied().unwrap_or(false));
    let boxes: Vec<(Point3<f64>, Point3<f64>)> = bodies.iter().map(|b| b.aabb(0.0)).collect();
    let mut order: Vec<usize> = (0..bodies.len()).collect();
    order.sort_by(|&i, &j| boxes[i].0.x.total_cmp(&boxes[j].0.x));
    let mut worst: Option<SelfOverlap> = None;
    for (k, &i) in order.iter().enumerate() {
        let (lo_i, hi_i) = boxes[i];
        for &j in &order[k + 1..] {
            let (lo_j, hi_j) = boxes[j];
            if lo_j.x > hi_i.x {
                break; // sorted by lower x: no later box reaches back
            }
            if lo_j.y > hi_i.y || lo_i.y > hi_j.y || lo_j.z > hi_i.z || lo_i.z > hi_j.z {
                continue;
            }
            let (a, b) = (&bodies[i], &bodies[j]);
            if !pairs.checked(a.link, b.link) || !(marked(a.link) || marked(b.link)) {
                continue;
            }
            let depth = body_pair_depth(a, b);
            if depth > 0.0 && worst.is_none_or(|w| depth > w.depth) {
                worst = Some(SelfOverlap {
                    depth,
                    links: (a.link.min(b.link), a.link.max(b.link)),
                });
                if depth > stop_above {
                    return worst;
                }
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::SuperellipsoidShape;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn sah_model() -> HandModel {
        HandModel::from_toml_str(include_str!("../../../data/hands/sah.toml"), "sah.toml")
            .expect("the SAH file is valid")
    }

    fn body(link: u16, a: [f64; 3], e: [f64; 2], t: [f64; 3], r: Vector3<f64>) -> HandBody {
        HandBody {
            link,
            pose: Isometry3::from_parts(
                Translation3::new(t[0], t[1], t[2]),
                UnitQuaternion::from_scaled_axis(r),
            ),
            shape: SuperellipsoidShape {
                semi_axes: a,
                exponents: e,
            },
        }
    }

    #[test]
    fn two_spheres_overlap_by_the_sum_of_radii_minus_the_distance() {
        for (d, want) in [(0.025, 0.005), (0.0299, 0.0001), (0.031, 0.0), (0.01, 0.02)] {
            let a = body(0, [0.01; 3], [1.0, 1.0], [0.0; 3], Vector3::zeros());
            let b = body(
                1,
                [0.02; 3],
                [1.0, 1.0],
                [d * 0.6, d * 0.8, 0.0],
                Vector3::new(0.3, 0.2, 0.1),
            );
            let got = body_pair_depth(&a, &b);
            assert!((got - want).abs() < 1e-6, "d {d}: {got} vs {want}");
        }
    }

    #[test]
    fn box_like_bodies_face_to_face_overlap_by_the_face_gap() {
        // Two rounded boxes (ε = 0.1) side by side along x, 2 mm into each other: the
        // shortest separation is along x, 2 mm (the rounding is far from the faces' centres).
        let a = body(
            0,
            [0.02, 0.01, 0.01],
            [0.1, 0.1],
            [0.0; 3],
            Vector3::zeros(),
        );
        let b = body(
            1,
            [0.02, 0.01, 0.01],
            [0.1, 0.1],
            [0.038, 0.0, 0.0],
            Vector3::zeros(),
        );
        let got = body_pair_depth(&a, &b);
        assert!((got - 0.002).abs() < 2e-5, "{got}");
    }

    #[test]
    fn sweep_finds_the_same_deepest_pair_as_every_pair() {
        // A row of random bodies: the sort-and-sweep must find exactly what testing every
        // checked pair finds.
        let mut rng = crate::rng::SplitMix64::new(0x9E37_79B9_7F4A_7C15);
        let mut u = move || rng.next_f64();
        let model = sah_model();
        let pairs = SelfCollisionPairs::new(&model);
        let nl = model.links.len() as u16;
        for _ in 0..50 {
            let bodies: Vec<HandBody> = (0..30)
                .map(|k| {
                    body(
                        (k as u16) % nl,
                        [0.005 + 0.02 * u(), 0.005 + 0.02 * u(), 0.005 + 0.02 * u()],
                        [0.3 + 1.7 * u(), 0.3 + 1.7 * u()],
                        [0.2 * u(), 0.1 * u(), 0.1 * u()],
                        Vector3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 6.0,
                    )
                })
                .collect();
            let mut brute: Option<SelfOverlap> = None;
            for i in 0..bodies.len() {
                for j in i + 1..bodies.len() {
                    let (a, b) = (&bodies[i], &bodies[j]);
                    if !pairs.checked(a.link, b.link) {
                        continue;
                    }
                    let d = body_pair_depth(a, b);
                    if d > 0.0 && brute.is_none_or(|w| d > w.depth) {
                        brute = Some(SelfOverlap {
                            depth: d,
                            links: (a.link.min(b.link), a.link.max(b.link)),
                        });
                    }
                }
            }
            let swept = deepest_self_overlap(&bodies, &pairs, None, f64::INFINITY);
            match (swept, brute) {
                (Some(s), Some(b)) => assert!((s.depth - b.depth).abs() < 1e-12),
                (s, b) => assert_eq!(s, b),
            }
        }
    }

    #[test]
    fn joined_and_allowed_links_are_not_checked() {
        let model = sah_model();
        let pairs = SelfCollisionPairs::new(&model);
        let l = |n: &str| model.link_index(n).unwrap() as u16;
        assert!(!pairs.checked(l("palm"), l("fore_base")));
        assert!(!pairs.checked(l("fore_proximal"), l("fore_middle")));
        assert!(!pairs.checked(l("thumb_distal"), l("thumb_distal")));
        assert!(pairs.checked(l("thumb_distal"), l("fore_distal")));
        assert!(pairs.checked(l("fore_proximal"), l("middle_proximal")));
        for p in &model.self_collision.allow {
            assert!(!pairs.checked(l(&p.links[0]), l(&p.links[1])));
        }
    }
}
