//! Fast marching against the great-circle distance on spheres (issue 3, geodesic tests).

use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::{great_circle_distance, jittered_sphere, obtuse_fraction};

const R_SPHERE: f64 = 0.05;
const R_PATCH: f64 = 0.03;
const JITTER: f64 = 0.8;

/// Mean relative error of the FMM distance against the great-circle distance over the vertices
/// within `R_PATCH` (beyond 10% of it, where a relative error is meaningful), for a few sources.
fn mean_relative_error(mesh: &SurfaceMesh, sources: &[u32]) -> f64 {
    let topo = MeshTopology::new(mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let (mut sum, mut n) = (0.0, 0usize);
    for &s in sources {
        let field = fm.run(mesh, &topo, s, R_PATCH);
        let ps = mesh.positions[s as usize];
        for v in 0..mesh.vertex_count() as u32 {
            let exact = great_circle_distance(R_SPHERE, &ps, &mesh.positions[v as usize]);
            let d = field.distance(v);
            if exact <= R_PATCH * 0.98 {
                assert!(d.is_finite(), "vertex {v} at {exact} m not reached");
            }
            if exact > 1.02 * R_PATCH {
                assert!(
                    d.is_infinite(),
                    "vertex {v} at {exact} m has distance {d} beyond R"
                );
            }
            if exact > 0.1 * R_PATCH && exact <= R_PATCH * 0.98 {
                sum += (d - exact).abs() / exact;
                n += 1;
            }
        }
    }
    sum / n as f64
}

#[test]
fn jittered_sphere_has_about_half_obtuse_triangles_and_unfolds_them() {
    let mesh = jittered_sphere(R_SPHERE, 10_000, JITTER, 7);
    assert!((9_000..=11_000).contains(&mesh.vertex_count()));
    let frac = obtuse_fraction(&mesh);
    eprintln!(
        "obtuse fraction {frac:.3}, corners {:?}",
        MeshTopology::new(&mesh).obtuse_corner_counts()
    );
    assert!((0.4..=0.6).contains(&frac), "obtuse fraction {frac}");
    let topo = MeshTopology::new(&mesh);
    let (obtuse, unfolded) = topo.obtuse_corner_counts();
    assert!(obtuse > 0);
    // On a closed mesh every obtuse corner should find its virtual vertex.
    assert!(
        unfolded as f64 >= 0.99 * obtuse as f64,
        "{unfolded} of {obtuse} obtuse corners unfolded"
    );
}

#[test]
fn fmm_matches_great_circle_distance_within_one_percent_on_a_jittered_sphere() {
    let mesh = jittered_sphere(R_SPHERE, 10_000, JITTER, 7);
    let err = mean_relative_error(&mesh, &[0, 1234, 5000, 9000]);
    eprintln!("jittered sphere, ~10k vertices: mean relative error {err:.5}");
    assert!(err <= 0.01, "mean relative error {err}");
}

#[test]
fn fmm_error_falls_as_the_sphere_is_refined() {
    let errors: Vec<f64> = [650, 2600, 10_000]
        .iter()
        .map(|&n| {
            let mesh = jittered_sphere(R_SPHERE, n, JITTER, 11);
            mean_relative_error(&mesh, &[3, 300, 600])
        })
        .collect();
    eprintln!("errors by refinement: {errors:?}");
    assert!(errors[0] > errors[1] && errors[1] > errors[2], "{errors:?}");
}

#[test]
fn truncation_keeps_work_proportional_to_the_patch() {
    let mesh = jittered_sphere(R_SPHERE, 10_000, JITTER, 7);
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let touched = fm.run(&mesh, &topo, 17, 0.01).touched().len();
    // A geodesic disc of 10 mm on a 50 mm sphere covers 1 − cos(0.2) ≈ 2% of the area (≈200
    // vertices); the narrow band and contour margin add a few rings.
    assert!(
        touched < 600,
        "touched {touched} vertices of {}",
        mesh.vertex_count()
    );
    // Reuse: a second run from another source gives the same as a fresh workspace.
    let again: Vec<f64> = {
        let f = fm.run(&mesh, &topo, 4000, 0.02);
        (0..mesh.vertex_count() as u32)
            .map(|v| f.distance(v))
            .collect()
    };
    let mut fresh = FastMarching::new(mesh.vertex_count());
    let f = fresh.run(&mesh, &topo, 4000, 0.02);
    for v in 0..mesh.vertex_count() as u32 {
        assert_eq!(again[v as usize].to_bits(), f.distance(v).to_bits());
    }
}
