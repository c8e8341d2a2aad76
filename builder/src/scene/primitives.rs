//! Small closed marker meshes: spheres for contact points and arrows for contact normals
//! (paper Fig. 7). Both are closed, outward-oriented triangle meshes with every vertex on the
//! ideal surface, so they shade and export like any object.

use crate::mesh::{pole_ring_triangles, SurfaceMesh};
use nalgebra::{Point3, Rotation3, Unit, Vector3};
use std::f64::consts::PI;

/// A UV sphere of `radius` centred at the origin: `segments` around the z axis (≥ 3) and
/// `rings` from pole to pole (≥ 2), one vertex at each pole. Vertices lie exactly on the
/// sphere; the mesh is closed with `segments·(rings − 1) + 2` vertices.
pub fn uv_sphere(radius: f64, segments: usize, rings: usize) -> SurfaceMesh {
    let mut mesh = uv_surface(segments, rings, |eta, omega| {
        Point3::new(
            radius * eta.cos() * omega.cos(),
            radius * eta.cos() * omega.sin(),
            radius * eta.sin(),
        )
    });
    // The exact sphere normals, not the faceted area-weighted ones.
    mesh.normals = mesh
        .positions
        .iter()
        .map(|p| p.coords.try_normalize(0.0).unwrap_or_else(Vector3::z))
        .collect();
    mesh
}

/// A superellipsoid in its own frame (Barr's parametrisation, the shape of the hand
/// bodies): x = a1·cos^ε1 η·cos^ε2 ω, y = a2·cos^ε1 η·sin^ε2 ω, z = a3·sin^ε1 η with signed
/// powers, so that F = ((x/a1)^(2/ε2) + (y/a2)^(2/ε2))^(ε2/ε1) + (z/a3)^(2/ε1) = 1 at every
/// vertex. Same topology as [`uv_sphere`]; area-weighted normals (the edges of box-like
/// bodies stay crisp).
pub fn superellipsoid(
    semi_axes: [f64; 3],
    exponents: [f64; 2],
    segments: usize,
    rings: usize,
) -> SurfaceMesh {
    let spow = |v: f64, e: f64| v.signum() * v.abs().powf(e);
    let [a1, a2, a3] = semi_axes;
    let [e1, e2] = exponents;
    uv_surface(segments, rings, |eta, omega| {
        let ce = spow(eta.cos(), e1);
        Point3::new(
            a1 * ce * spow(omega.cos(), e2),
            a2 * ce * spow(omega.sin(), e2),
            a3 * spow(eta.sin(), e1),
        )
    })
}

/// A closed UV-parametrised surface: latitude η from +π/2 (north pole, one vertex) to −π/2
/// (south pole), longitude ω anticlockwise about +z, faces counter-clockwise from outside.
fn uv_surface(
    segments: usize,
    rings: usize,
    point: impl Fn(f64, f64) -> Point3<f64>,
) -> SurfaceMesh {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut positions = Vec::with_capacity(segments * (rings - 1) + 2);
    positions.push(point(0.5 * PI, 0.0));
    for r in 1..rings {
        let eta = 0.5 * PI - PI * r as f64 / rings as f64;
        for s in 0..segments {
            let omega = 2.0 * PI * s as f64 / segments as f64;
            positions.push(point(eta, omega));
        }
    }
    positions.push(point(-0.5 * PI, 0.0));
    SurfaceMesh::new(positions, pole_ring_triangles(rings - 1, segments))
}

/// An arrow from `tail` along `direction` of total `length`: a cylindrical shaft of
/// `radius` over the first 70 % and a cone of twice the radius to the tip, `segments`
/// around (≥ 3). `None` when the direction is zero or not finite, or a size is not positive.
pub fn arrow(
    tail: &Point3<f64>,
    direction: &Vector3<f64>,
    length: f64,
    radius: f64,
    segments: usize,
) -> Option<SurfaceMesh> {
    let dir = Unit::try_new(*direction, 1e-12)?;
    let usable = length.is_finite()
        && length > 0.0
        && radius.is_finite()
        && radius > 0.0
        && dir.iter().all(|v| v.is_finite())
        && tail.coords.iter().all(|v| v.is_finite());
    if !usable {
        return None;
    }
    let segments = segments.max(3);
    let shaft = 0.7 * length;
    // Built along +z, then turned onto `dir`.
    let mut positions = vec![Point3::origin()];
    let circle = |r: f64, z: f64, positions: &mut Vec<Point3<f64>>| {
        for s in 0..segments {
            let phi = 2.0 * PI * s as f64 / segments as f64;
            positions.push(Point3::new(r * phi.cos(), r * phi.sin(), z));
        }
    };
    circle(radius, 0.0, &mut positions); // 1..: shaft bottom
    circle(radius, shaft, &mut positions); // 1+n..: shaft top
    circle(2.0 * radius, shaft, &mut positions); // 1+2n..: head base
    positions.push(Point3::new(0.0, 0.0, length));
    let tip = (positions.len() - 1) as u32;
    let at = |ring: usize, s: usize| (1 + ring * segments + s % segments) as u32;
    let mut triangles = Vec::with_capacity(6 * segments);
    for s in 0..segments {
        // Bottom cap faces −z.
        triangles.push([0, at(0, s + 1), at(0, s)]);
        // Shaft side.
        triangles.push([at(0, s), at(0, s + 1), at(1, s + 1)]);
        triangles.push([at(0, s), at(1, s + 1), at(1, s)]);
        // Annulus under the head, facing −z.
        triangles.push([at(1, s), at(1, s + 1), at(2, s + 1)]);
        triangles.push([at(1, s), at(2, s + 1), at(2, s)]);
        // Cone.
        triangles.push([at(2, s), at(2, s + 1), tip]);
    }
    let rotation = Rotation3::rotation_between(&Vector3::z(), &dir)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), PI));
    for p in &mut positions {
        *p = tail + rotation * p.coords;
    }
    Some(SurfaceMesh::new(positions, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_vertices_lie_on_the_sphere_and_enclose_less_than_the_ball() {
        let m = uv_sphere(0.5, 24, 12);
        assert_eq!(m.positions.len(), 24 * 11 + 2);
        for p in &m.positions {
            assert!((p.coords.norm() - 0.5).abs() < 1e-12);
        }
        let ball = 4.0 / 3.0 * PI * 0.125;
        let v = m.signed_volume();
        // An inscribed polyhedron: positive (outward), below the ball, and close to it.
        assert!(v > 0.95 * ball && v < ball, "{v} vs {ball}");
    }

    #[test]
    fn arrow_points_along_its_direction_and_is_outward() {
        let d = Vector3::new(1.0, -2.0, 0.5);
        let tail = Point3::new(0.1, 0.2, 0.3);
        let m = arrow(&tail, &d, 0.2, 0.01, 16).unwrap();
        let tip = m.positions.last().unwrap();
        assert!((tip - (tail + d.normalize() * 0.2)).norm() < 1e-12);
        // Volume of shaft + cone, inscribed polygons: 16-gon area = 8 r² sin(π/8)·2.
        let poly = |r: f64| 0.5 * 16.0 * r * r * (2.0 * PI / 16.0).sin();
        let expect = poly(0.01) * 0.14 + poly(0.02) * 0.06 / 3.0;
        assert!((m.signed_volume() - expect).abs() < 1e-9 * expect.max(1.0));
        assert!(arrow(&tail, &Vector3::zeros(), 0.2, 0.01, 16).is_none());
        // Straight down still works (rotation_between has no unique answer there).
        let down = arrow(&tail, &-Vector3::z(), 0.2, 0.01, 8).unwrap();
        assert!((down.positions.last().unwrap().z - (0.3 - 0.2)).abs() < 1e-12);
        assert!(down.signed_volume() > 0.0);
    }

    #[test]
    fn superellipsoid_vertices_satisfy_the_inside_outside_function() {
        let (a, e) = ([0.03, 0.01, 0.02], [0.4, 0.8]);
        let m = superellipsoid(a, e, 24, 16);
        for p in &m.positions {
            let f = ((p.x / a[0]).abs().powf(2.0 / e[1]) + (p.y / a[1]).abs().powf(2.0 / e[1]))
                .powf(e[1] / e[0])
                + (p.z / a[2]).abs().powf(2.0 / e[0]);
            assert!((f - 1.0).abs() < 1e-9, "F = {f}");
        }
        // Box-like: the volume approaches the box's 8·a1·a2·a3 from below, outward.
        let v = m.signed_volume();
        let bx = 8.0 * a[0] * a[1] * a[2];
        assert!(v > 0.5 * bx && v < bx, "{v} vs {bx}");
        // ε = 1, 1 is the ellipsoid.
        let ell = superellipsoid([0.5, 0.5, 0.5], [1.0, 1.0], 24, 12);
        for (p, q) in ell.positions.iter().zip(&uv_sphere(0.5, 24, 12).positions) {
            assert!((p - q).norm() < 1e-12);
        }
    }
}
