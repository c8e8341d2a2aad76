//! Closed-form superellipsoids for collision primitives. A sphere is exact; a box and a
//! cylinder become superellipsoids with small exponents (the limits ε → 0 of Jaklič et al.
//! §2.1: ε1, ε2 → 0 is the box [−a, a], ε1 → 0 with ε2 = 1 the cylinder); a capsule gets the
//! ε1 that maximises the volume IoU, computed exactly on the shared axis of revolution.
//!
//! Every body is posed in the primitive's own frame (identity pose, z the axis of cylinders
//! and capsules); the caller composes the primitive's pose.

use graspdb_schema::hand::Superellipsoid;
use graspdb_schema::Pose;

/// A sphere of radius r: a = (r, r, r), ε = (1, 1), exact.
pub fn sphere(radius: f64) -> Superellipsoid {
    body([radius; 3], [1.0, 1.0])
}

/// A box of half-extents h: a = h, ε1 = ε2 = `exponent` (small: 0.2 keeps 96 % of the box's
/// volume, eq. 2.60 of Jaklič et al., and stays smooth enough for a 2 mm hand-mesh grid).
pub fn cuboid(half_extents: [f64; 3], exponent: f64) -> Superellipsoid {
    body(half_extents, [exponent, exponent])
}

/// A cylinder of radius r and half-length h along z: a = (r, r, h), ε1 = `exponent`,
/// ε2 = 1 (round cross-sections).
pub fn cylinder(radius: f64, half_length: f64, exponent: f64) -> Superellipsoid {
    body([radius, radius, half_length], [exponent, 1.0])
}

/// A capsule of radius r and straight half-length h along z: the superellipsoid of
/// revolution a = (r, r, h + r) (same length, same girth), ε2 = 1, with the ε1 in [0.1, 1]
/// of largest volume IoU ([`capsule_iou`]), found by golden-section search.
pub fn capsule(radius: f64, half_length: f64) -> Superellipsoid {
    let a3 = half_length + radius;
    let iou = |e1: f64| capsule_iou(radius, half_length, e1);
    let (mut lo, mut hi) = (0.1f64, 1.0f64);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let (mut f1, mut f2) = (iou(x1), iou(x2));
    for _ in 0..40 {
        if f1 < f2 {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = iou(x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = iou(x1);
        }
    }
    body([radius, radius, a3], [0.5 * (lo + hi), 1.0])
}

/// Volume IoU of the capsule (r, h) and the superellipsoid of revolution a = (r, r, h + r),
/// ε = (ε1, 1). Both are solids of revolution about z, so the volumes are integrals of π·ρ(z)²
/// over z (Simpson's rule, 2000 intervals on the half-length): the capsule's radius is r on
/// the straight part and √(r² − (|z| − h)²) on the caps; the superellipsoid's is
/// r·(1 − |z/a3|^(2/ε1))^(ε1/2).
pub fn capsule_iou(radius: f64, half_length: f64, e1: f64) -> f64 {
    let a3 = half_length + radius;
    let rho_c = |z: f64| {
        if z <= half_length {
            radius
        } else {
            (radius * radius - (z - half_length).powi(2))
                .max(0.0)
                .sqrt()
        }
    };
    let rho_s = |z: f64| {
        radius
            * (1.0 - (z / a3).min(1.0).powf(2.0 / e1))
                .max(0.0)
                .powf(e1 / 2.0)
    };
    let n = 2000;
    let dz = a3 / n as f64;
    let (mut inter, mut union) = (0.0, 0.0);
    for i in 0..=n {
        let z = i as f64 * dz;
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let (c, s) = (rho_c(z), rho_s(z));
        inter += w * c.min(s).powi(2);
        union += w * c.max(s).powi(2);
    }
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

fn body(semi_axes: [f64; 3], exponents: [f64; 2]) -> Superellipsoid {
    Superellipsoid {
        semi_axes,
        exponents,
        pose: Pose::IDENTITY,
    }
}
