//! Shape index, curvatures and symmetry distance on analytic surfaces (issue 3).

use graspdb_builder::descriptor::{describe_patch, DescribedPatch, DescriptorParams};
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_fixtures::analytic_meshes::{cylinder, height_field, icosphere, saddle};
use nalgebra::Vector3;

fn describe(mesh: &SurfaceMesh, v: u32, negate: bool) -> DescribedPatch {
    let topo = MeshTopology::new(mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    describe_patch(
        mesh,
        &topo,
        &mut fm,
        v,
        &DescriptorParams::default(),
        negate,
    )
    .unwrap()
}

/// Mean symmetry distance per point-and-reflection (m): Sd / (2·M·K).
fn mean_sd(p: &DescribedPatch) -> f64 {
    let d = &p.descriptor;
    d.symmetry_distance / (2.0 * d.circles as f64 * d.points as f64)
}

#[test]
fn sphere_is_a_convex_cap_and_a_concave_one_from_inside() {
    let mesh = icosphere(0.05, 10_000);
    let out = describe(&mesh, 100, false);
    let d = &out.descriptor;
    assert!((d.shape_index - 1.0).abs() <= 0.05, "Si {}", d.shape_index);
    for k in [d.kappa_min, d.kappa_max] {
        assert!((k - 20.0).abs() < 2.0, "κ {k} (1/r = 20)");
    }
    assert!(d.is_complete());
    assert_eq!(d.normal_variation.len(), 8 * 50);
    // n_{m,k}·n = cos(r_m / R_sphere) on a sphere.
    for m in 0..8 {
        let expect = ((0.03 * (m + 1) as f64 / 8.0) / 0.05).cos();
        for &c in d.circle(m) {
            assert!(
                (c as f64 - expect).abs() < 0.01,
                "circle {m}: {c} vs {expect}"
            );
        }
    }
    assert!(
        mean_sd(&out) < 0.01 * 0.03,
        "Sd per point {}",
        mean_sd(&out)
    );
    let inside = describe(&mesh, 100, true).descriptor;
    assert!(
        (inside.shape_index + 1.0).abs() <= 0.05,
        "Si {}",
        inside.shape_index
    );
    assert!(inside.kappa_max < 0.0);
    // The frame flips with the normal and stays right-handed.
    let n = Vector3::from(d.frame[2]);
    assert!((Vector3::from(inside.frame[2]) + n).norm() < 1e-12);
}

fn assert_right_handed(frame: &[[f64; 3]; 3]) {
    let (x, y, z) = (
        Vector3::from(frame[0]),
        Vector3::from(frame[1]),
        Vector3::from(frame[2]),
    );
    assert!((x.cross(&y) - z).norm() < 1e-9, "{frame:?}");
    assert!((x.norm() - 1.0).abs() < 1e-9 && (y.norm() - 1.0).abs() < 1e-9);
}

#[test]
fn cylinder_side_is_half_convex_with_lambda_min_along_the_axis() {
    let mesh = cylinder(0.04, 0.3, 128, 150);
    let v = (75 * 128) as u32; // mid-height, far from the caps
    let out = describe(&mesh, v, false);
    let d = &out.descriptor;
    assert!((d.shape_index - 0.5).abs() <= 0.05, "Si {}", d.shape_index);
    assert!(d.kappa_min.abs() < 1.0, "κmin {}", d.kappa_min);
    // A quadric fitted to circular arcs spanning ±0.75 rad overestimates 1/r by ~10%; the
    // shape index (a ratio) is unaffected since κmin stays 0.
    assert!(
        (d.kappa_max - 25.0).abs() < 0.15 * 25.0,
        "κmax {} (1/r = 25)",
        d.kappa_max
    );
    assert!(Vector3::from(d.frame[0]).dot(&Vector3::z()).abs() > 0.99);
    assert_right_handed(&d.frame);
    assert!(!d.umbilic && d.is_complete());
    assert!(
        mean_sd(&out) < 0.01 * 0.03,
        "Sd per point {}",
        mean_sd(&out)
    );
    let inside = describe(&mesh, v, true).descriptor;
    assert!(
        (inside.shape_index + 0.5).abs() <= 0.05,
        "Si {}",
        inside.shape_index
    );
    assert_right_handed(&inside.frame);
}

#[test]
fn symmetric_saddle_has_zero_shape_index() {
    let r = 0.05;
    let mesh = saddle(0.1, 100, r);
    let v = (50 * 101 + 50) as u32;
    let d = describe(&mesh, v, false).descriptor;
    assert!(d.shape_index.abs() <= 0.05, "Si {}", d.shape_index);
    assert!(
        (d.kappa_max - 1.0 / r).abs() < 0.15 / r,
        "κmax {}",
        d.kappa_max
    );
    assert!(
        (d.kappa_min + 1.0 / r).abs() < 0.15 / r,
        "κmin {}",
        d.kappa_min
    );
    // w = (x² − y²)/2r along +z: bending away from +z along y, so κmax (convex) is along y.
    assert!(Vector3::from(d.frame[1]).dot(&Vector3::y()).abs() > 0.99);
    assert_right_handed(&d.frame);
}

#[test]
fn a_plane_is_planar_with_defined_values() {
    let mesh = height_field(0.1, 100, |_, _| 0.0);
    let d = describe(&mesh, (50 * 101 + 50) as u32, false).descriptor;
    assert_eq!((d.shape_index, d.curvedness), (0.0, 0.0));
    assert!(d.umbilic);
    assert!(d.normal_variation.iter().all(|&c| (c - 1.0).abs() < 1e-6));
}

#[test]
fn an_off_centre_bump_is_clearly_asymmetric() {
    // A Gaussian bump 12 mm off the centre: mirror-symmetric about one axis at most.
    let bump = height_field(0.1, 100, |x, y| {
        0.008 * (-((x - 0.012).powi(2) + y * y) / (0.01f64).powi(2)).exp()
    });
    let centre = (50 * 101 + 50) as u32;
    let asym = mean_sd(&describe(&bump, centre, false));
    let sphere = mean_sd(&describe(&icosphere(0.05, 10_000), 100, false));
    let cyl = mean_sd(&describe(
        &cylinder(0.04, 0.3, 128, 150),
        (75 * 128) as u32,
        false,
    ));
    eprintln!("Sd per point: bump {asym:e}, sphere {sphere:e}, cylinder {cyl:e}");
    assert!(
        asym > 10.0 * sphere.max(cyl),
        "bump {asym}, sphere {sphere}, cyl {cyl}"
    );
    assert!(asym > 0.02 * 0.03, "bump {asym}");
}
