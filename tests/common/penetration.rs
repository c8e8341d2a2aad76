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
//!
//! Include it with `#[path = "common/penetration.rs"] mod penetration;`.

#![allow(dead_code)]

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

/// Points on the analytic surface of the closed cylinder of radius `r` about the z axis,
/// z ∈ [0, h], at most `spacing` apart: the side, and both caps on concentric rings.
pub fn cylinder_points(r: f64, h: f64, spacing: f64) -> Vec<[f64; 3]> {
    let tau = std::f64::consts::TAU;
    let mut out = Vec::new();
    let around = ((tau * r / spacing).ceil() as usize).max(3);
    let rows = ((h / spacing).ceil() as usize).max(1);
    for k in 0..=rows {
        let z = h * k as f64 / rows as f64;
        for i in 0..around {
            let t = tau * i as f64 / around as f64;
            out.push([r * t.cos(), r * t.sin(), z]);
        }
    }
    let rings = ((r / spacing).ceil() as usize).max(1);
    for z in [0.0, h] {
        out.push([0.0, 0.0, z]);
        for k in 1..=rings {
            let rk = r * k as f64 / rings as f64;
            let n = ((tau * rk / spacing).ceil() as usize).max(3);
            for i in 0..n {
                let t = tau * i as f64 / n as f64;
                out.push([rk * t.cos(), rk * t.sin(), z]);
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
