//! The superellipsoid fitter against analytic truth: surfaces sampled from known
//! superellipsoids recover their parameters, primitives map in closed form with the volume
//! ratios of Jaklič et al. eq. 2.60, a perfect fit has IoU ≈ 1, and a poorly fitting link is
//! split.

use graspdb_builder::hand::fitting::primitive_fit::capsule_iou;
use graspdb_builder::hand::fitting::superellipsoid_fit::{
    fit_superellipsoid, principal_axis_guesses, LsqOptions,
};
use graspdb_builder::hand::fitting::{
    fit_link, CollisionPart, CollisionShape, FitError, FitOptions, LinkGeometry,
};
use graspdb_fixtures::analytic_meshes::{pole_ring_triangles, FirstPole};
use nalgebra::{Isometry3, Point3, Vector3};

/// sign(c)·|c|^e, the signed power of the superellipsoid parametrisation.
fn spow(c: f64, e: f64) -> f64 {
    c.signum() * c.abs().powf(e)
}

/// The parametric surface point (η latitude, ω longitude) of Jaklič et al. eq. 2.10; shares
/// nothing with the implicit function the fitter minimises.
fn param_point(a: [f64; 3], e: [f64; 2], eta: f64, omega: f64) -> Point3<f64> {
    Point3::new(
        a[0] * spow(eta.cos(), e[0]) * spow(omega.cos(), e[1]),
        a[1] * spow(eta.cos(), e[0]) * spow(omega.sin(), e[1]),
        a[2] * spow(eta.sin(), e[0]),
    )
}

/// A closed triangle mesh of the superellipsoid on an (η, ω) grid.
fn superellipsoid_mesh(
    a: [f64; 3],
    e: [f64; 2],
    pose: &Isometry3<f64>,
) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let (nu, nv) = (40usize, 80usize);
    let mut pos = vec![pose * param_point(a, e, -std::f64::consts::FRAC_PI_2, 0.0)];
    for i in 1..nu {
        let eta = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / nu as f64;
        for j in 0..nv {
            let omega = std::f64::consts::TAU * j as f64 / nv as f64;
            pos.push(pose * param_point(a, e, eta, omega));
        }
    }
    pos.push(pose * param_point(a, e, std::f64::consts::FRAC_PI_2, 0.0));
    (pos, pole_ring_triangles(nu - 1, nv, FirstPole::Bottom))
}

/// ln Γ by the Lanczos approximation (g = 7, n = 9), for the analytic volumes.
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    let x = x - 1.0;
    let mut s = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        s += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

fn beta(a: f64, b: f64) -> f64 {
    (ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)).exp()
}

/// Volume of a superellipsoid, Jaklič et al. eq. 2.60: 2·a1a2a3·ε1ε2·B(ε1/2 + 1, ε1)·B(ε2/2, ε2/2).
fn volume(a: [f64; 3], e: [f64; 2]) -> f64 {
    2.0 * a[0]
        * a[1]
        * a[2]
        * e[0]
        * e[1]
        * beta(e[0] / 2.0 + 1.0, e[0])
        * beta(e[1] / 2.0, e[1] / 2.0)
}

fn single(shape: CollisionShape, pose: Isometry3<f64>) -> LinkGeometry {
    LinkGeometry {
        parts: vec![CollisionPart { shape, pose }],
    }
}

fn some_pose() -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(0.01, -0.02, 0.03),
        Vector3::new(0.4, -0.3, 0.7),
    )
}

#[test]
fn least_squares_recovers_a_known_superellipsoid() {
    let a = [0.03, 0.018, 0.05];
    let e = [0.5, 0.8];
    let pose = some_pose();
    // Points at scattered (η, ω), not on the mesh grid.
    let mut pts = Vec::new();
    for k in 0..400 {
        let eta = -1.5 + 3.0 * ((k as f64 * 0.618_034) % 1.0);
        let omega = std::f64::consts::TAU * ((k as f64 * 0.414_214) % 1.0);
        pts.push(pose * param_point(a, e, eta, omega));
    }
    let best = principal_axis_guesses(&pts, [1.0, 1.0])
        .iter()
        .map(|g| fit_superellipsoid(&pts, g, &LsqOptions::default()))
        .min_by(|x, y| x.cost.total_cmp(&y.cost))
        .expect("three guesses");
    // z (the ε1 axis) is determined; x and y may swap by a quarter turn about z.
    assert!((best.semi_axes[2] - a[2]).abs() < 1e-4, "{best:?}");
    let mut xy = [best.semi_axes[0], best.semi_axes[1]];
    xy.sort_by(f64::total_cmp);
    assert!(
        (xy[0] - a[1]).abs() < 1e-4 && (xy[1] - a[0]).abs() < 1e-4,
        "{best:?}"
    );
    assert!((best.exponents[0] - e[0]).abs() < 0.01, "{best:?}");
    assert!((best.exponents[1] - e[1]).abs() < 0.01, "{best:?}");
    assert!((best.pose.translation.vector - pose.translation.vector).norm() < 1e-5);
    let z_fit = best.pose.rotation * Vector3::z();
    let z_true = pose.rotation * Vector3::z();
    assert!(z_fit.dot(&z_true).abs() > 1.0 - 1e-6, "{z_fit} vs {z_true}");
}

#[test]
fn a_superellipsoid_mesh_fits_with_iou_near_one() {
    let a = [0.012, 0.02, 0.035];
    let e = [0.4, 0.7];
    let (pos, tris) = superellipsoid_mesh(a, e, &some_pose());
    let (bodies, report) =
        fit_link(&LinkGeometry::from_mesh(pos, tris), &FitOptions::default()).expect("fits");
    assert_eq!(bodies.len(), 1, "{report:?}");
    assert!(report.volume_iou > 0.97, "{report:?}");
    assert!(report.max_surface_distance < 1e-3, "{report:?}");
}

#[test]
fn sphere_maps_exactly() {
    let (bodies, report) = fit_link(
        &single(CollisionShape::Sphere { radius: 0.02 }, some_pose()),
        &FitOptions::default(),
    )
    .expect("fits");
    assert_eq!(bodies[0].semi_axes, [0.02; 3]);
    assert_eq!(bodies[0].exponents, [1.0, 1.0]);
    let t = bodies[0].pose.translation;
    assert!((Vector3::from(t) - some_pose().translation.vector).norm() < 1e-12);
    assert!(report.volume_iou > 0.995, "{report:?}");
    // Only the tessellation's chord error (r·(1 − cos(π/48)) ≈ 4e-5) remains.
    assert!(report.max_surface_distance < 1e-4, "{report:?}");
}

#[test]
fn box_and_cylinder_map_in_closed_form() {
    let opts = FitOptions::default();
    let eps = opts.edge_exponent;
    let h = [0.01, 0.02, 0.03];
    let (bodies, report) = fit_link(
        &single(CollisionShape::Cuboid { half_extents: h }, some_pose()),
        &opts,
    )
    .expect("fits");
    assert_eq!(bodies[0].semi_axes, h);
    assert_eq!(bodies[0].exponents, [eps, eps]);
    // The superellipsoid lies inside the box, so IoU = its volume over the box's.
    let ratio = volume(h, [eps, eps]) / (8.0 * h[0] * h[1] * h[2]);
    assert!(
        (report.volume_iou - ratio).abs() < 0.01,
        "{report:?} vs {ratio}"
    );
    assert!(ratio > 0.95);

    let (bodies, report) = fit_link(
        &single(
            CollisionShape::Cylinder {
                radius: 0.015,
                half_length: 0.04,
            },
            some_pose(),
        ),
        &opts,
    )
    .expect("fits");
    assert_eq!(bodies[0].semi_axes, [0.015, 0.015, 0.04]);
    assert_eq!(bodies[0].exponents, [eps, 1.0]);
    let ratio = volume([0.015, 0.015, 0.04], [eps, 1.0])
        / (2.0 * std::f64::consts::PI * 0.015 * 0.015 * 0.04);
    assert!(
        (report.volume_iou - ratio).abs() < 0.01,
        "{report:?} vs {ratio}"
    );
}

#[test]
fn capsule_best_fit_agrees_with_sampling() {
    let (r, h) = (0.009, 0.02);
    let (bodies, report) = fit_link(
        &single(
            CollisionShape::Capsule {
                radius: r,
                half_length: h,
            },
            Isometry3::identity(),
        ),
        &FitOptions::default(),
    )
    .expect("fits");
    let b = &bodies[0];
    assert_eq!(b.semi_axes, [r, r, r + h]);
    let exact = capsule_iou(r, h, b.exponents[0]);
    // The chosen ε1 is a maximum of the exact IoU.
    assert!(exact >= capsule_iou(r, h, b.exponents[0] + 0.02));
    assert!(exact >= capsule_iou(r, h, b.exponents[0] - 0.02));
    assert!(exact > 0.95, "{exact}");
    assert!(
        (report.volume_iou - exact).abs() < 0.01,
        "{report:?} vs {exact}"
    );
}

/// A closed mesh along x with square cross-sections of the given (x, half-size).
fn stepped_bar(sections: &[(f64, f64)]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut pos = Vec::new();
    for &(x, s) in sections {
        for (y, z) in [(-s, -s), (s, -s), (s, s), (-s, s)] {
            pos.push(Point3::new(x, y, z));
        }
    }
    let mut tris = Vec::new();
    for i in 0..sections.len() - 1 {
        for k in 0..4u32 {
            let a = (4 * i) as u32 + k;
            let b = (4 * i) as u32 + (k + 1) % 4;
            tris.push([a, b, b + 4]);
            tris.push([a, b + 4, a + 4]);
        }
    }
    let last = (4 * (sections.len() - 1)) as u32;
    tris.push([0, 2, 1]);
    tris.push([0, 3, 2]);
    tris.push([last, last + 1, last + 2]);
    tris.push([last, last + 2, last + 3]);
    (pos, tris)
}

#[test]
fn a_poor_single_fit_is_split_along_the_principal_axis() {
    // A dumbbell: two 2 cm cubes joined by a thin 4 mm bar, 9 cm long.
    let (pos, tris) = stepped_bar(&[
        (-0.045, 0.01),
        (-0.025, 0.01),
        (-0.025, 0.002),
        (0.025, 0.002),
        (0.025, 0.01),
        (0.045, 0.01),
    ]);
    let geometry = LinkGeometry::from_mesh(pos, tris);
    let one = FitOptions {
        max_bodies: 1,
        ..FitOptions::default()
    };
    let (_, single) = fit_link(&geometry, &one).expect("fits");
    let (bodies, split) = fit_link(&geometry, &FitOptions::default()).expect("fits");
    assert!(bodies.len() >= 2 && bodies.len() <= 3, "{split:?}");
    assert!(
        split.volume_iou > single.volume_iou + 0.1,
        "{single:?} {split:?}"
    );
    assert!(split.volume_iou > 0.7, "{split:?}");
}

#[test]
fn bad_geometry_is_refused_naming_the_part() {
    assert_eq!(
        fit_link(&LinkGeometry::default(), &FitOptions::default()),
        Err(FitError::Empty)
    );
    let geometry = LinkGeometry {
        parts: vec![
            CollisionPart {
                shape: CollisionShape::Sphere { radius: 0.01 },
                pose: Isometry3::identity(),
            },
            CollisionPart {
                shape: CollisionShape::Capsule {
                    radius: -0.01,
                    half_length: 0.02,
                },
                pose: Isometry3::identity(),
            },
        ],
    };
    let err = fit_link(&geometry, &FitOptions::default()).unwrap_err();
    assert!(matches!(err, FitError::BadPart { part: 1, .. }), "{err}");
    let nan_mesh = LinkGeometry::from_mesh(
        vec![
            Point3::new(f64::NAN, 0.0, 0.0),
            Point3::origin(),
            Point3::new(0.0, 1.0, 0.0),
        ],
        vec![[0, 1, 2]],
    );
    assert!(fit_link(&nan_mesh, &FitOptions::default()).is_err());
}

/// The LAAS SAH link meshes (CAD triangle soups, mostly not closed) each fit into one to
/// three bodies with a finite report, printed per link. Their IoU is not asserted: some links
/// are rings or open shells whose parity volume is not the solid a hand model needs.
/// Skipped with a note when `../shared/data` is absent.
#[test]
fn laas_sah_link_meshes_fit_and_report() {
    use graspdb_builder::mesh::io::{parse_raw, MeshFormat};
    let Some(dir) = graspdb_fixtures::shared_data::sah_laas_links() else {
        return;
    };
    let entries = std::fs::read_dir(&dir).unwrap();
    let mut files: Vec<_> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    files.sort();
    let mut worst = 1.0f64;
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "off"))
    {
        let bytes = std::fs::read(f).unwrap();
        let raw = parse_raw(&bytes, MeshFormat::Off, &f.display().to_string()).unwrap();
        // Three bodies at most keeps this quick: the soups' volumes are not what is tested.
        let opts = FitOptions {
            max_bodies: 3,
            ..FitOptions::default()
        };
        let (bodies, report) = fit_link(
            &LinkGeometry::from_mesh(raw.positions, raw.triangles),
            &opts,
        )
        .unwrap();
        eprintln!(
            "{}: {} bodies, IoU {:.3}, largest distance {:.4} m ({:?})",
            f.file_name().unwrap().to_string_lossy(),
            bodies.len(),
            report.volume_iou,
            report.max_surface_distance,
            report.methods
        );
        assert!((1..=3).contains(&bodies.len()), "{report:?}");
        assert!(report.volume_iou.is_finite() && report.max_surface_distance.is_finite());
        worst = worst.min(report.volume_iou);
    }
    eprintln!("worst IoU {worst:.3}");
}
