//! Penetration depth and contacts of one posed hand body against the object model.

use super::object::ObjectModel;
use super::superellipsoid::SuperellipsoidShape;
use nalgebra::{Isometry3, Point3, Vector3};

/// One superellipsoid of the hand, posed in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandBody {
    /// Index of its link in `HandModel::links`.
    pub link: u16,
    /// Object ← body.
    pub pose: Isometry3<f64>,
    pub shape: SuperellipsoidShape,
}

impl HandBody {
    /// Axis-aligned bounds in the object frame, from the support map in ±x, ±y, ±z (exact
    /// for the body), grown by `margin`.
    pub fn aabb(&self, margin: f64) -> (Point3<f64>, Point3<f64>) {
        let mut lo = Point3::origin();
        let mut hi = Point3::origin();
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = 1.0;
            hi[i] = self.reach(&e) + margin;
            lo[i] = -self.reach(&-e) - margin;
        }
        (lo, hi)
    }

    /// The largest `x · dir` over the body's points x (object frame): its support function.
    pub fn reach(&self, dir: &Vector3<f64>) -> f64 {
        let r = self.pose.rotation;
        let far = r * self.shape.support(&(r.inverse() * dir)).coords;
        (far + self.pose.translation.vector).dot(dir)
    }

    /// The same body moved by `m` (object ← object).
    pub fn moved(&self, m: &Isometry3<f64>) -> HandBody {
        HandBody {
            pose: m * self.pose,
            ..*self
        }
    }
}

/// Depth by which `body` penetrates the object: the largest radial depth (−radial distance)
/// of an object surface point inside the body, and — because surface points only see the
/// surface — when the body's centre is inside the object, at least the centre's distance to
/// the surface plus the body's smallest semi-axis (a body wholly inside the object has no
/// surface point in it but must move that far to get out). 0 when free.
///
/// Stops as soon as the depth exceeds `stop_above` (the caller only needs to know that it
/// penetrates); the returned value is then a lower bound.
pub fn body_penetration(object: &ObjectModel, body: &HandBody, stop_above: f64) -> f64 {
    let (lo, hi) = body.aabb(0.0);
    if lo.x > object.upper.x
        || lo.y > object.upper.y
        || lo.z > object.upper.z
        || hi.x < object.lower.x
        || hi.y < object.lower.y
        || hi.z < object.lower.z
    {
        return 0.0;
    }
    let inv = body.pose.inverse();
    let [a1, a2, a3] = body.shape.semi_axes;
    let mut depth: f64 = 0.0;
    let mut any_inside = false;
    object.for_cells_in_box(&lo, &hi, |centre, r, idx| {
        // A cell whose ball misses the body's box holds no point the test below would keep.
        let c = inv * centre;
        if c.x.abs() >= a1 + r || c.y.abs() >= a2 + r || c.z.abs() >= a3 + r {
            return true;
        }
        for &i in idx {
            let Some(q) = object.points.get(i as usize) else {
                continue;
            };
            let p = inv * q;
            if p.x.abs() >= a1 || p.y.abs() >= a2 || p.z.abs() >= a3 {
                continue;
            }
            let d = body.shape.radial_distance(&p);
            if d < 0.0 {
                any_inside = true;
                depth = depth.max(-d);
                if depth > stop_above {
                    return false;
                }
            }
        }
        true
    });
    if depth > stop_above {
        return depth;
    }
    let centre = Point3::from(body.pose.translation.vector);
    if !any_inside || depth > 0.0 {
        let (dist, inside) = object.surface_distance(&centre);
        if inside {
            let min_a = a1.min(a2).min(a3);
            depth = depth.max(dist + min_a);
        }
    }
    depth
}

/// Appends to `out` the indices of object surface points whose radial distance to `body` is
/// at most `distance` (inside points included).
pub fn body_contacts(object: &ObjectModel, body: &HandBody, distance: f64, out: &mut Vec<u32>) {
    let (lo, hi) = body.aabb(distance);
    let inv = body.pose.inverse();
    let [a1, a2, a3] = body.shape.semi_axes;
    let (b1, b2, b3) = (a1 + distance, a2 + distance, a3 + distance);
    object.for_cells_in_box(&lo, &hi, |centre, r, idx| {
        let c = inv * centre;
        if c.x.abs() > b1 + r || c.y.abs() > b2 + r || c.z.abs() > b3 + r {
            return true;
        }
        for &i in idx {
            let Some(q) = object.points.get(i as usize) else {
                continue;
            };
            let p = inv * q;
            // Outside the box grown by `distance` the Euclidean (hence radial) distance
            // exceeds it.
            if p.x.abs() > b1 || p.y.abs() > b2 || p.z.abs() > b3 {
                continue;
            }
            if body.shape.radial_distance(&p) <= distance {
                out.push(i);
            }
        }
        true
    });
}
