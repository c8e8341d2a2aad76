//! The Kimmel–Sethian unfolding of obtuse corners, on hand-made fans.

use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::SurfaceMesh;
use nalgebra::Point3;

fn p(x: f64, y: f64) -> Point3<f64> {
    Point3::new(x, y, 0.0)
}

/// c = 0 with an obtuse corner of 120° in face (c, a, b); the face beyond ab has its third
/// vertex w at polar angle 60°, inside the causality section [30°, 90°].
#[test]
fn one_step_unfolding_finds_the_vertex_in_the_section() {
    let b_angle = 120f64.to_radians();
    let positions = vec![
        p(0.0, 0.0),                     // c
        p(1.0, 0.0),                     // a
        p(b_angle.cos(), b_angle.sin()), // b
        p(1.0, 3f64.sqrt()),             // w at 60°, distance 2
    ];
    let mesh = SurfaceMesh::new(positions, vec![[0, 1, 2], [2, 1, 3]]);
    let topo = MeshTopology::new(&mesh);
    assert_eq!(topo.obtuse_corner_counts(), (1, 1));
    let vv = topo.virtual_vertex(0, 0).unwrap();
    assert_eq!(vv.vertex, 3);
    assert!((vv.position.x - 1.0).abs() < 1e-12 && (vv.position.y - 3f64.sqrt()).abs() < 1e-12);
    assert_eq!(topo.virtual_users(3).collect::<Vec<_>>(), vec![(0, 0)]);
}

/// The first unfolded vertex w1 (at 15°) lies outside the section [30°, 90°] on a's side, so
/// the unfolding continues across edge (w1, b) and finds w2 at 60°.
#[test]
fn unfolding_continues_until_a_vertex_is_inside_the_section() {
    let b_angle = 120f64.to_radians();
    let w1 = 15f64.to_radians();
    let positions = vec![
        p(0.0, 0.0),
        p(1.0, 0.0),
        p(b_angle.cos(), b_angle.sin()),
        p(1.5 * w1.cos(), 1.5 * w1.sin()),
        p(
            2.0 * 60f64.to_radians().cos(),
            2.0 * 60f64.to_radians().sin(),
        ),
    ];
    // c a b;  across ab: b a w1;  across (w1, b): b w1 w2.
    let mesh = SurfaceMesh::new(positions, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
    let topo = MeshTopology::new(&mesh);
    let vv = topo.virtual_vertex(0, 0).unwrap();
    assert_eq!(vv.vertex, 4);
    assert!((vv.position - nalgebra::Vector2::new(1.0, 3f64.sqrt())).norm() < 1e-12);
}

/// Folding the fan out of the plane does not change the unfolded position: it is intrinsic
/// (edge lengths only).
#[test]
fn unfolding_is_intrinsic() {
    let b_angle = 120f64.to_radians();
    let c = p(0.0, 0.0);
    let a = p(1.0, 0.0);
    let b = p(b_angle.cos(), b_angle.sin());
    let flat_w = p(1.0, 3f64.sqrt());
    // Rotate w about the hinge ab by 40°.
    let axis = nalgebra::Unit::new_normalize(b - a);
    let rot = nalgebra::Rotation3::from_axis_angle(&axis, 40f64.to_radians());
    let w = a + rot * (flat_w - a);
    let mesh = SurfaceMesh::new(vec![c, a, b, w], vec![[0, 1, 2], [2, 1, 3]]);
    let topo = MeshTopology::new(&mesh);
    let vv = topo.virtual_vertex(0, 0).unwrap();
    assert!((vv.position - nalgebra::Vector2::new(1.0, 3f64.sqrt())).norm() < 1e-12);
}

/// Through the virtual triangle the obtuse corner gets the exact planar distance from a
/// distant source, where an edge-only (Dijkstra) update would overestimate it.
#[test]
fn obtuse_corner_is_updated_through_its_virtual_triangles() {
    // A flat strip: source s far beyond ab; c is the obtuse corner.
    let b_angle = 120f64.to_radians();
    let positions = vec![
        p(0.0, 0.0),                     // 0 c
        p(1.0, 0.0),                     // 1 a
        p(b_angle.cos(), b_angle.sin()), // 2 b
        p(1.0, 3f64.sqrt()),             // 3 w
        p(1.2, 4.0),                     // 4 s, the source
    ];
    let faces = vec![[0, 1, 2], [2, 1, 3], [1, 4, 3], [3, 4, 2]];
    let mesh = SurfaceMesh::new(positions.clone(), faces);
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(5);
    let field = fm.run(&mesh, &topo, 4, 100.0);
    let exact = (positions[4] - positions[0]).norm();
    let d = field.distance(0);
    // The strip is convex, so the geodesic is the straight segment s → c, which passes
    // through triangle (a, w) – c, i.e. a virtual triangle.
    assert!((d - exact).abs() < 1e-9, "got {d}, exact {exact}");
}
