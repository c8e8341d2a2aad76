//! Independent penetration check of grasp JSON (`plan --json`, `query --json`), written from
//! design.md alone and sharing no code with the builder's adjustment or collision model.
//!
//! Every body of a grasp is `{"link", "pose": {"translation": [x,y,z], "rotation":
//! [qx,qy,qz,qw]}, "semi_axes": [a1,a2,a3], "exponents": [e1,e2]}`, posed object ← body. A
//! point p of the object's surface is taken into the body frame, u = R^T (p − t), and tested
//! with the superellipsoid inside-outside function (Jaklič, Leonardis, Solina, eq. 2.10)
//!
//! F(u) = (|u1/a1|^(2/e2) + |u2/a2|^(2/e2))^(e2/e1) + |u3/a3|^(2/e1),
//!
//! F < 1 inside. The depth is the radial one, |u| (F^(−e1/2) − 1): the distance from u to the
//! surface point on the ray from the centre through u (F is homogeneous of degree 2/e1 along
//! rays, so that point is u·F^(−e1/2)). It is ≥ the Euclidean depth, so the check is
//! conservative.

use serde_json::Value;

/// One hand body as the JSON gives it.
#[derive(Debug, Clone)]
pub struct Body {
    pub link: String,
    pub translation: [f64; 3],
    /// Unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
    pub semi_axes: [f64; 3],
    pub exponents: [f64; 2],
}

fn f64s<const N: usize>(v: &Value, what: &str) -> [f64; N] {
    let a = v
        .as_array()
        .unwrap_or_else(|| panic!("{what}: not an array: {v}"));
    assert_eq!(a.len(), N, "{what}: expected {N} numbers: {v}");
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: not a number: {x}"));
    }
    out
}

/// The `bodies` of one grasp object of the JSON.
pub fn bodies_of(grasp: &Value) -> Vec<Body> {
    let bodies = grasp["bodies"]
        .as_array()
        .unwrap_or_else(|| panic!("grasp without a `bodies` array: {grasp}"));
    bodies
        .iter()
        .map(|b| {
            let rotation: [f64; 4] = f64s(&b["pose"]["rotation"], "pose.rotation");
            let n = rotation.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-6, "rotation not unit: {rotation:?}");
            Body {
                link: b["link"].as_str().unwrap_or("?").to_string(),
                translation: f64s(&b["pose"]["translation"], "pose.translation"),
                rotation,
                semi_axes: f64s(&b["semi_axes"], "semi_axes"),
                exponents: f64s(&b["exponents"], "exponents"),
            }
        })
        .collect()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// v rotated by the inverse of the unit quaternion q = (x, y, z, w):
/// v' = v + 2w(c × v) + 2 c × (c × v) with c = −(x, y, z).
fn rotate_inverse(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let c = [-q[0], -q[1], -q[2]];
    let t = cross(c, v).map(|x| 2.0 * x);
    let ct = cross(c, t);
    [
        v[0] + q[3] * t[0] + ct[0],
        v[1] + q[3] * t[1] + ct[1],
        v[2] + q[3] * t[2] + ct[2],
    ]
}

impl Body {
    /// Radius of a sphere about the centre that holds the body (the box of semi-axes holds
    /// every superellipsoid with exponents in (0, 2]).
    pub fn reach(&self) -> f64 {
        self.semi_axes.iter().map(|a| a * a).sum::<f64>().sqrt()
    }

    /// How deep `p` (object frame) lies inside the body (radial depth, m); 0 outside.
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        let d = [
            p[0] - self.translation[0],
            p[1] - self.translation[1],
            p[2] - self.translation[2],
        ];
        if d.iter().map(|x| x * x).sum::<f64>() > self.reach() * self.reach() {
            return 0.0;
        }
        let u = rotate_inverse(self.rotation, d);
        let [a1, a2, a3] = self.semi_axes;
        let [e1, e2] = self.exponents;
        let f = ((u[0] / a1).abs().powf(2.0 / e2) + (u[1] / a2).abs().powf(2.0 / e2)).powf(e2 / e1)
            + (u[2] / a3).abs().powf(2.0 / e1);
        if f >= 1.0 {
            return 0.0;
        }
        let r = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        if f <= 0.0 {
            // The centre itself: as deep as the smallest semi-axis.
            return a1.min(a2).min(a3);
        }
        r * (f.powf(-e1 / 2.0) - 1.0)
    }
}

/// Points on a triangle mesh at most `spacing` apart along every edge: a barycentric lattice
/// on every face (vertices and edges included).
pub fn surface_points(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    spacing: f64,
) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for t in triangles {
        let [p0, p1, p2] = t.map(|i| positions[i as usize]);
        let len = |a: [f64; 3], b: [f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let longest = len(p0, p1).max(len(p1, p2)).max(len(p2, p0));
        let n = ((longest / spacing).ceil() as usize).max(1);
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (a, b) = (i as f64 / n as f64, j as f64 / n as f64);
                let c = 1.0 - a - b;
                out.push([
                    a * p0[0] + b * p1[0] + c * p2[0],
                    a * p0[1] + b * p1[1] + c * p2[1],
                    a * p0[2] + b * p1[2] + c * p2[2],
                ]);
            }
        }
    }
    out
}

/// The deepest point of `points` inside any of `bodies`: (depth, link, point).
pub fn deepest(bodies: &[Body], points: &[[f64; 3]]) -> (f64, String, [f64; 3]) {
    let mut worst = (0.0, String::new(), [0.0; 3]);
    for b in bodies {
        for &p in points {
            let d = b.depth(p);
            if d > worst.0 {
                worst = (d, b.link.clone(), p);
            }
        }
    }
    worst
}

/// Asserts that no point lies deeper than `tolerance` (m) inside any body of `grasp`.
pub fn assert_penetration_free(grasp: &Value, points: &[[f64; 3]], tolerance: f64) {
    let bodies = bodies_of(grasp);
    assert!(!bodies.is_empty(), "grasp has no bodies: {grasp}");
    let (d, link, p) = deepest(&bodies, points);
    assert!(
        d <= tolerance,
        "grasp rank {}: object point {p:?} lies {:.3} mm inside body of link {link}",
        grasp["rank"],
        d * 1e3
    );
}

/// Surface point of a body (body frame) at latitude η ∈ [−π/2, π/2] and longitude
/// ω ∈ [−π, π] (Jaklič et al., eq. 2.9, with signed powers).
fn surface_point(a: [f64; 3], e: [f64; 2], eta: f64, omega: f64) -> [f64; 3] {
    let sp = |x: f64, p: f64| x.signum() * x.abs().powf(p);
    [
        a[0] * sp(eta.cos(), e[0]) * sp(omega.cos(), e[1]),
        a[1] * sp(eta.cos(), e[0]) * sp(omega.sin(), e[1]),
        a[2] * sp(eta.sin(), e[0]),
    ]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Body {
    /// `p` (object frame) in the body frame.
    fn local(&self, p: [f64; 3]) -> [f64; 3] {
        rotate_inverse(
            self.rotation,
            [
                p[0] - self.translation[0],
                p[1] - self.translation[1],
                p[2] - self.translation[2],
            ],
        )
    }

    /// Half-extents, along the object frame's axes, of the box that holds the body.
    fn half_extents(&self) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (j, a) in self.semi_axes.iter().enumerate() {
            let mut e = [0.0; 3];
            e[j] = 1.0;
            // Column j of R is R e_j = (R^-1)^-1 e_j; rotate e_j forward by q.
            let q = self.rotation;
            let inv = [-q[0], -q[1], -q[2], q[3]];
            let col = rotate_inverse(inv, e);
            for k in 0..3 {
                out[k] += col[k].abs() * a;
            }
        }
        out
    }

    /// The inside-outside function F at body-frame point `u` (< 1 inside).
    fn inside_outside(&self, u: [f64; 3]) -> f64 {
        let [a1, a2, a3] = self.semi_axes;
        let [e1, e2] = self.exponents;
        ((u[0] / a1).abs().powf(2.0 / e2) + (u[1] / a2).abs().powf(2.0 / e2)).powf(e2 / e1)
            + (u[2] / a3).abs().powf(2.0 / e1)
    }

    /// Euclidean distance from body-frame point `u` to the body's surface: the nearest point
    /// of a 48 × 96 parametric grid, then refined by pattern search in (η, ω) with halving
    /// steps.
    fn surface_distance(&self, u: [f64; 3]) -> f64 {
        let (a, e) = (self.semi_axes, self.exponents);
        let half_pi = std::f64::consts::FRAC_PI_2;
        let pi = std::f64::consts::PI;
        let d = |eta: f64, omega: f64| dist(surface_point(a, e, eta, omega), u);
        let (mut best, mut eta, mut omega) = (f64::INFINITY, 0.0, 0.0);
        for i in 0..=48 {
            let et = -half_pi + pi * i as f64 / 48.0;
            for k in 0..96 {
                let om = -pi + 2.0 * pi * k as f64 / 96.0;
                let v = d(et, om);
                if v < best {
                    (best, eta, omega) = (v, et, om);
                }
            }
        }
        let mut step = pi / 48.0;
        while step > 1e-7 {
            let mut moved = false;
            for (de, dw) in [(step, 0.0), (-step, 0.0), (0.0, step), (0.0, -step)] {
                let (et, om) = ((eta + de).clamp(-half_pi, half_pi), omega + dw);
                let v = d(et, om);
                if v < best {
                    (best, eta, omega, moved) = (v, et, om, true);
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        best
    }
}

/// How deep two bodies overlap, measured by sampling and independent of the builder: the
/// largest Euclidean depth, inside one body, of a point of the other (both ways), over a
/// lattice of spacing `h` across the intersection of their bounding boxes. Every point of one
/// body lies at most the penetration depth (the shortest separating translation) inside the
/// other, so this never exceeds it; it can fall short of it by up to h·√3/2. Stops once
/// above `stop_above`.
pub fn overlap_depth(a: &Body, b: &Body, h: f64, stop_above: f64) -> f64 {
    if dist(a.translation, b.translation) >= a.reach() + b.reach() {
        return 0.0;
    }
    // Each body lies in its box of semi-axes; that box's half-extent along world axis k is
    // Σ_j |R_kj| a_j.
    let (ea, eb) = (a.half_extents(), b.half_extents());
    let lo: Vec<f64> = (0..3)
        .map(|k| (a.translation[k] - ea[k]).max(b.translation[k] - eb[k]))
        .collect();
    let hi: Vec<f64> = (0..3)
        .map(|k| (a.translation[k] + ea[k]).min(b.translation[k] + eb[k]))
        .collect();
    if (0..3).any(|k| lo[k] >= hi[k]) {
        return 0.0;
    }
    let n: Vec<usize> = (0..3)
        .map(|k| ((hi[k] - lo[k]) / h).ceil() as usize + 1)
        .collect();
    let mut worst: f64 = 0.0;
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let p = [
                    lo[0] + i as f64 * h,
                    lo[1] + j as f64 * h,
                    lo[2] + k as f64 * h,
                ];
                let (ua, ub) = (a.local(p), b.local(p));
                if a.inside_outside(ua) >= 1.0 || b.inside_outside(ub) >= 1.0 {
                    continue;
                }
                // p is in both: it is a point of a lying inside b and of b lying inside a.
                // The radial depth bounds the Euclidean one from above: skip points that
                // cannot beat the current worst.
                for (body, u, q) in [(a, ua, p), (b, ub, p)] {
                    if body.depth(q) <= worst {
                        continue;
                    }
                    worst = worst.max(body.surface_distance(u));
                }
                if worst > stop_above {
                    return worst;
                }
            }
        }
    }
    worst
}

/// Link pairs of a hand that must stay apart, from the hand file's data alone: every pair of
/// distinct links that no joint joins directly and that `self_collision.allow` does not list.
pub fn checked_link_pairs(hand: &graspdb_schema::HandModel) -> Vec<(String, String)> {
    let joined = |a: &str, b: &str| {
        hand.joints
            .iter()
            .any(|j| (j.parent == a && j.child == b) || (j.parent == b && j.child == a))
            || hand.self_collision.allow.iter().any(|p| {
                (p.links[0] == a && p.links[1] == b) || (p.links[0] == b && p.links[1] == a)
            })
    };
    let mut out = Vec::new();
    for (i, a) in hand.links.iter().enumerate() {
        for b in &hand.links[i + 1..] {
            if !joined(&a.name, &b.name) {
                out.push((a.name.clone(), b.name.clone()));
            }
        }
    }
    out
}

/// The deepest overlap between bodies of the checked link pairs of one grasp's `bodies`:
/// (depth, link, link). Lattice spacing `h`.
pub fn deepest_self_overlap(
    bodies: &[Body],
    pairs: &[(String, String)],
    h: f64,
    stop_above: f64,
) -> (f64, String, String) {
    let mut worst = (0.0, String::new(), String::new());
    for (i, a) in bodies.iter().enumerate() {
        for b in &bodies[i + 1..] {
            let checked = pairs
                .iter()
                .any(|(x, y)| (*x == a.link && *y == b.link) || (*x == b.link && *y == a.link));
            if !checked {
                continue;
            }
            let d = overlap_depth(a, b, h, stop_above);
            if d > worst.0 {
                worst = (d, a.link.clone(), b.link.clone());
                if d > stop_above {
                    return worst;
                }
            }
        }
    }
    worst
}

/// Asserts that no two bodies of checked link pairs of `grasp` overlap deeper than
/// `tolerance` (m), measured by [`overlap_depth`] on a lattice of spacing `h`.
pub fn assert_no_self_overlap(grasp: &Value, pairs: &[(String, String)], h: f64, tolerance: f64) {
    let bodies = bodies_of(grasp);
    let (d, a, b) = deepest_self_overlap(&bodies, pairs, h, tolerance);
    assert!(
        d <= tolerance,
        "grasp rank {}: links {a} and {b} overlap by {:.3} mm",
        grasp["rank"],
        d * 1e3
    );
}

/// Largest distance (m) from a contact of `grasp` to the nearest of its bodies: the radial
/// distance (≥ the Euclidean one) to each body, the smallest over bodies, the largest over
/// contacts.
pub fn farthest_contact(grasp: &Value) -> f64 {
    let bodies = bodies_of(grasp);
    let mut worst: f64 = 0.0;
    for c in grasp["contacts"].as_array().into_iter().flatten() {
        let p: [f64; 3] = f64s(&c["point"], "contact.point");
        let nearest = bodies
            .iter()
            .map(|b| {
                let u = b.local(p);
                let f = b.inside_outside(u);
                let r = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                if f <= 0.0 {
                    0.0
                } else {
                    (r * (1.0 - f.powf(-b.exponents[0] / 2.0))).max(0.0)
                }
            })
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(nearest);
    }
    worst
}

/// The contacts of `grasp` as the `quality --contacts` file expects them.
pub fn contacts_file_text(grasp: &Value) -> String {
    let contacts: Vec<Value> = grasp["contacts"]
        .as_array()
        .unwrap_or_else(|| panic!("grasp without contacts: {grasp}"))
        .iter()
        .map(|c| serde_json::json!({"point": c["point"], "normal": c["normal"]}))
        .collect();
    serde_json::to_string(&contacts).unwrap()
}

#[cfg(test)]
mod self_check {
    use super::*;

    fn sphere_body(t: [f64; 3], q: [f64; 4]) -> Body {
        Body {
            link: "b".into(),
            translation: t,
            rotation: q,
            semi_axes: [0.01, 0.02, 0.04],
            exponents: [1.0, 1.0],
        }
    }

    #[test]
    fn overlap_of_two_spheres_is_the_sum_of_radii_minus_the_distance() {
        let ball = |x: f64, r: f64| Body {
            link: "s".into(),
            translation: [x, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
            semi_axes: [r; 3],
            exponents: [1.0, 1.0],
        };
        let (a, b) = (ball(0.0, 0.01), ball(0.027, 0.02));
        let d = overlap_depth(&a, &b, 0.0002, f64::INFINITY);
        // True depth 3 mm; the lattice can miss it by up to h·√3/2.
        assert!(d <= 0.003 + 1e-6 && d > 0.003 - 0.0002, "{d}");
        assert_eq!(overlap_depth(&a, &ball(0.031, 0.02), 0.0005, 1.0), 0.0);
    }

    #[test]
    fn penetration_check_depth_of_an_ellipsoid_is_analytic() {
        // Ellipsoid (e = 1) with semi-axes 1, 2, 4 cm, rotated 90° about z: its 2 cm axis now
        // lies along x. A point at x = 1.5 cm is 5 mm deep radially (along x, the ray is an axis).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let b = sphere_body([0.1, 0.0, 0.0], [0.0, 0.0, s, s]);
        assert!((b.depth([0.115, 0.0, 0.0]) - 0.005).abs() < 1e-12);
        assert!((b.depth([0.1, 0.005, 0.0]) - 0.005).abs() < 1e-12);
        assert_eq!(b.depth([0.121, 0.0, 0.0]), 0.0);
        assert_eq!(b.depth([0.1, 0.011, 0.0]), 0.0);
    }
}
