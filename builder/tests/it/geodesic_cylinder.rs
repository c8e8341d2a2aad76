//! Fast marching on a cylinder's side against the distance in the unrolled plane.

use std::f64::consts::TAU;

use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_fixtures::analytic_meshes::cylinder;

#[test]
fn fmm_on_a_cylinder_side_equals_the_unrolled_planar_distance() {
    let (radius, height, segments, rings) = (0.04, 0.3, 128usize, 150usize);
    let mesh = cylinder(radius, height, segments, rings);
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    // The side is made of flat quads, so it unrolls isometrically onto a plane in which one
    // segment is a chord wide: x = (Δθ / (2π/n))·chord, y = Δz.
    let chord = 2.0 * radius * (std::f64::consts::PI / segments as f64).sin();
    let source = (rings / 2 * segments) as u32; // angle 0, mid-height
    let ps = mesh.positions[source as usize];
    let r = 0.03;
    let field = fm.run(&mesh, &topo, source, r);
    let (mut sum, mut n) = (0.0, 0usize);
    for v in 0..((rings + 1) * segments) as u32 {
        let p = mesh.positions[v as usize];
        let mut dtheta = p.y.atan2(p.x) - ps.y.atan2(ps.x);
        dtheta = (dtheta + TAU / 2.0).rem_euclid(TAU) - TAU / 2.0;
        let x = dtheta / (TAU / segments as f64) * chord;
        let exact = (x * x + (p.z - ps.z).powi(2)).sqrt();
        if exact > 0.1 * r && exact < 0.98 * r {
            let d = field.distance(v);
            sum += (d - exact).abs() / exact;
            n += 1;
        }
    }
    let err = sum / n as f64;
    eprintln!("cylinder side: mean relative error {err:.5} over {n} vertices");
    assert!(n > 500);
    assert!(err <= 0.01, "mean relative error {err}");
}
