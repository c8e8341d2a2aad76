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
        let r = self.pose.rotation;
        let t = self.pose.translation.vector;
        let mut lo = Point3::origin();
        let mut hi = Point3::origin();
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = 1.0;
            let up = r * self.shape.support(&(r.inverse() * e)).coords;
            let down = r * self.shape.support(&(r.inverse() * -e)).coords;
            hi[i] = up[i] + t[i] + margin;
            lo[i] = down[i] + t[i] - margin;
        }
        (lo, hi)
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// The grid prunes whole cells before testing points; depth and contacts must equal a
    /// brute-force pass over every surface point (the definitions, with no grid at all).
    #[test]
    fn cell_pruning_matches_brute_force_over_every_point() {
        let mesh = crate::mesh::primitives::cylinder(0.03, 0.16, 72, 48);
        let object = ObjectModel::new(&mesh, 0.002).unwrap();
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut touching, mut penetrating) = (0, 0);
        for _ in 0..200 {
            let shape = SuperellipsoidShape {
                semi_axes: [
                    0.005 + 0.03 * uniform(),
                    0.005 + 0.02 * uniform(),
                    0.005 + 0.01 * uniform(),
                ],
                exponents: [0.3 + 1.5 * uniform(), 0.3 + 1.5 * uniform()],
            };
            let t = Translation3::new(
                0.1 * uniform() - 0.05,
                0.1 * uniform() - 0.05,
                0.2 * uniform() - 0.02,
            );
            let axis = Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
            let r = UnitQuaternion::from_scaled_axis(axis * 6.0);
            let body = HandBody {
                link: 0,
                pose: Isometry3::from_parts(t, r),
                shape,
            };
            let inv = body.pose.inverse();
            // Brute force: every point, no box, no grid.
            let mut depth: f64 = 0.0;
            let mut contacts = Vec::new();
            for (i, q) in object.points.iter().enumerate() {
                let d = shape.radial_distance(&(inv * q));
                if d < 0.0 {
                    depth = depth.max(-d);
                }
                if d <= 0.006 {
                    contacts.push(i as u32);
                }
            }
            let (dist, inside) = object.surface_distance(&Point3::from(t.vector));
            if inside {
                let [a1, a2, a3] = shape.semi_axes;
                depth = depth.max(dist + a1.min(a2).min(a3));
            }
            let got = body_penetration(&object, &body, f64::INFINITY);
            assert!((got - depth).abs() < 1e-15, "{got} vs {depth}");
            let mut out = Vec::new();
            body_contacts(&object, &body, 0.006, &mut out);
            out.sort_unstable();
            assert_eq!(out, contacts);
            touching += usize::from(!contacts.is_empty());
            penetrating += usize::from(depth > 0.0);
        }
        // The random bodies exercise both outcomes.
        assert!(
            touching > 20 && penetrating > 20,
            "{touching} {penetrating}"
        );
        assert!(penetrating < 200);
    }
}
