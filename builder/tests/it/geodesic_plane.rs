//! On a plane, geodesic circles are Euclidean circles, counter-clockwise about +z.

use graspdb_builder::geodesic::circles::geodesic_circles;
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_fixtures::analytic_meshes::planar_grid;
use nalgebra::Vector3;

#[test]
fn circles_on_a_plane_are_circles_of_radius_r_in_ccw_order() {
    let mesh = planar_grid(0.1, 100); // 1 mm cells
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let centre_vertex = (50 * 101 + 50) as u32;
    let c = mesh.positions[centre_vertex as usize];
    assert!(c.coords.norm() < 1e-12);
    let circles = geodesic_circles(
        &mesh,
        &topo,
        &mut fm,
        centre_vertex,
        0.03,
        8,
        50,
        &Vector3::x(),
    )
    .unwrap();
    assert_eq!(circles.points.len(), 8);
    for (m, pts) in circles.points.iter().enumerate() {
        let r = 0.03 * (m + 1) as f64 / 8.0;
        assert!((circles.radii[m] - r).abs() < 1e-15);
        assert!(circles.complete[m], "circle {m} incomplete");
        assert_eq!(pts.len(), 50);
        for p in pts {
            let rho = (p - c).norm();
            assert!(
                (rho - r).abs() < 0.02 * r + 1e-4,
                "circle {m}: point at {rho}, r = {r}"
            );
            assert!(p.z.abs() < 1e-12);
        }
        // Counter-clockwise about +z, one turn, evenly spaced.
        let mut turn = 0.0;
        for k in 0..50 {
            let (a, b) = (pts[k] - c, pts[(k + 1) % 50] - c);
            let step = a.y.atan2(a.x);
            let next = b.y.atan2(b.x);
            let mut d = next - step;
            d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            assert!(d > 0.0, "circle {m} goes clockwise at {k}");
            turn += d;
        }
        assert!((turn - std::f64::consts::TAU).abs() < 1e-9);
        // Point 0 lies on the +x ray (polar angle 0).
        let p0 = pts[0] - c;
        assert!(
            p0.y.abs() < 1e-9 && p0.x > 0.0,
            "circle {m} starts at {p0:?}"
        );
        for n in &circles.normals[m] {
            assert!((n - Vector3::z()).norm() < 1e-12);
        }
    }
}

#[test]
fn a_contour_reaching_the_boundary_is_open_and_incomplete() {
    let mesh = planar_grid(0.1, 100);
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    // Source 10 mm from the edge x = −50 mm: circles beyond 10 mm run off the mesh.
    let v = (50 * 101 + 10) as u32;
    let circles = geodesic_circles(&mesh, &topo, &mut fm, v, 0.03, 6, 40, &Vector3::x()).unwrap();
    assert!(circles.complete[0]); // 5 mm
    assert!(!circles.complete[3] && !circles.complete[5]); // 20 mm, 30 mm: open arcs
    for pts in &circles.points {
        assert_eq!(pts.len(), 40);
    }
}
