//! The per-object memory budget (`graspdb_builder::budget`): each site's estimate against
//! counts made independently of it, and each site refusing an input over the budget before
//! allocating anything of its size (the process's peak resident set stays far below what the
//! input asked for).

use graspdb_builder::budget::{MemoryBudget, Site};
use graspdb_builder::collision::object::{surface_point_count, ObjectModel};
use graspdb_builder::collision::CollisionError;
use graspdb_builder::descriptor::patch::{
    check_describe, describe_bytes, describe_samples_within, DescriptorParams,
};
use graspdb_builder::hand::signed_distance::signed_distance_grid;
use graspdb_builder::hand::{check_hand_mesh, hand_mesh, hand_mesh_within, HandError};
use graspdb_builder::hand::{HandKinematics, DEFAULT_SPACING};
use graspdb_builder::mesh::io::{load_mesh_bytes_within, MeshErrorKind, MeshFormat};
use graspdb_fixtures::analytic_meshes::cube;
use graspdb_schema::HandModel;

/// Peak resident set of this process so far (bytes), from /proc (0 where there is none).
fn peak_rss() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map_or(0, |kib| kib * 1024)
}

/// A refusal's message names every one of `parts` (the count it refused, what to change).
fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "{part:?} in {message}");
    }
}

/// What "nothing large was allocated" means here: the inputs below ask for tens of GiB.
const SMALL: u64 = 1 << 30;

fn sah() -> HandKinematics {
    let path = format!("{}/../data/hands/sah.toml", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    HandKinematics::new(&HandModel::from_toml_str(&text, &path).unwrap()).unwrap()
}

/// The surface points of a unit cube at spacing 1/8, counted by hand: 8 vertices; 12 cube
/// edges of length 1 with 7 inner points each; 6 face diagonals of length √2 with
/// ⌈8√2⌉ − 1 = 11 each; and inside each of the 12 triangles (longest side √2, n = 12) the
/// (n − 1)(n − 2)/2 = 55 interior lattice points. The count is what is allocated.
#[test]
fn surface_point_count_is_the_analytic_count_and_what_is_allocated() {
    let mesh = cube(1.0);
    let expected = 8 + 12 * 7 + 6 * 11 + 12 * 55;
    let counted = surface_point_count(&mesh, 0.125, &MemoryBudget::default()).unwrap();
    assert_eq!(counted, expected);
    let model = ObjectModel::new(&mesh, 0.125).unwrap();
    assert_eq!(model.points.len(), expected);
    assert_eq!(model.points.capacity(), expected);
}

/// A 100 mm cube read as metres (a 100 m cube) at the 2 mm surface spacing asks for ~10¹⁰
/// points (hundreds of GiB): refused at once, naming the points and suggesting --unit.
#[test]
fn surface_points_over_budget_are_refused_before_allocating() {
    let e = ObjectModel::new(&cube(100.0), 0.002).unwrap_err();
    let CollisionError::Budget(b) = &e else {
        panic!("{e}")
    };
    assert_eq!(b.site, Site::SurfacePoints);
    assert!(b.estimate > 100 << 30, "{e}");
    assert_mentions(
        &e.to_string(),
        &[
            "surface points",
            "spacing 0.002",
            "--unit mm",
            "--longest-side",
        ],
    );
    assert!(peak_rss() < SMALL, "peak RSS {}", peak_rss());
}

/// The geodesic estimate is linear in the samples, each costing its descriptor (M·K f32
/// normal variations, M flags, the struct), and counts the topology once and a marching
/// workspace per worker.
#[test]
fn geodesic_estimate_counts_descriptors_topology_and_workspaces() {
    let p = DescriptorParams::default();
    let (n, f) = (10_000, 20_000);
    let one = describe_bytes(n, f, 1, &p, 1);
    let per_sample = describe_bytes(n, f, 2, &p, 1) - one;
    let mk = (p.circles * p.points) as f64;
    assert!(per_sample >= mk * 4.0 + p.circles as f64, "{per_sample}");
    let per_worker = describe_bytes(n, f, 1, &p, 2) - one;
    // distance (8) + state (1) per vertex at least.
    assert!(per_worker >= 9.0 * n as f64, "{per_worker}");
    // The topology: at least the face neighbours and corner frames (12 + 120 per face).
    assert!(one - per_worker >= 132.0 * f as f64);
}

/// Too many samples on a mesh for the budget: refused before the topology or any marching
/// workspace exists, naming the samples and the fix.
#[test]
fn geodesic_over_budget_names_samples_and_the_fix() {
    let mesh = graspdb_fixtures::analytic_meshes::icosphere(0.05, 2000);
    let p = DescriptorParams::default();
    let samples: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    let small = MemoryBudget::from_mib(1);
    let e = describe_samples_within(&mesh, &samples, &p, &small).unwrap_err();
    assert_eq!(e.site, Site::Geodesic);
    assert_mentions(&e.to_string(), &["samples", "fewer --samples"]);
    // The same within the default budget.
    assert!(check_describe(&mesh, samples.len(), &p, &MemoryBudget::default()).is_ok());
    let ok = describe_samples_within(&mesh, &samples[..4], &p, &MemoryBudget::default());
    assert_eq!(ok.unwrap().len(), 4);
}

/// The hand grid's size is the analytic one (points = nx·ny·nz of the layout, what is
/// allocated), and the marched mesh has fewer triangles than the estimate, for every SAH
/// preshape.
#[test]
fn hand_mesh_estimate_bounds_the_mesh() {
    let kin = sah();
    for p in &kin.model().preshapes {
        let joints = kin.preshape(&p.name).unwrap();
        let layout =
            check_hand_mesh(&kin, &joints, DEFAULT_SPACING, &MemoryBudget::default()).unwrap();
        let grid = signed_distance_grid(&kin.bodies(&joints), DEFAULT_SPACING).unwrap();
        assert_eq!(grid.dims, layout.dims);
        assert_eq!(grid.values.len(), layout.points);
        let mesh = hand_mesh(&kin, &joints, DEFAULT_SPACING).unwrap();
        let est = layout.estimated_triangles(DEFAULT_SPACING);
        let real = mesh.mesh.triangles.len() as f64;
        assert!(real < est, "{}: {real} triangles, estimate {est}", p.name);
        eprintln!(
            "{}: grid {:?}, {real} triangles (estimate {est:.0}, {:.1}×), {:.0} MiB estimated",
            p.name,
            layout.dims,
            est / real,
            layout.bytes(DEFAULT_SPACING) / (1u64 << 20) as f64
        );
    }
}

/// A hand grid at the finest spacing accepted (0.1 mm) is tens of GiB: refused before the
/// grid exists, by the check a build runs before committing anything and by the mesher
/// itself, naming the grid and `hand_mesh.grid_spacing`.
#[test]
fn hand_mesh_over_budget_is_refused_before_the_grid() {
    let kin = sah();
    let joints = kin.preshape(&kin.model().preshapes[0].name).unwrap();
    let budget = MemoryBudget::default();
    for e in [
        check_hand_mesh(&kin, &joints, 1e-4, &budget).unwrap_err(),
        hand_mesh_within(&kin, &joints, 1e-4, &budget).unwrap_err(),
    ] {
        let HandError::Budget(b) = &e else {
            panic!("{e}")
        };
        assert_eq!(b.site, Site::HandMesh);
        assert_mentions(
            &e.to_string(),
            &["grid at spacing 0.0001", "hand_mesh.grid_spacing"],
        );
    }
    assert!(peak_rss() < SMALL, "peak RSS {}", peak_rss());
}

/// A mesh file whose header's counts are over the budget is refused before the parser
/// reserves them (OFF, PLY), and a parsed mesh too large to clean up is refused before the
/// clean-up (OBJ); each error names the file.
#[test]
fn mesh_file_and_cleanup_over_budget_name_the_file() {
    let tiny = MemoryBudget::new(1000);
    let off = b"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let e = load_mesh_bytes_within(off, MeshFormat::Off, "t.off", &tiny).unwrap_err();
    let MeshErrorKind::Budget { source } = &e.kind else {
        panic!("{e}")
    };
    assert_eq!(source.site, Site::MeshCleanup);
    // 40 claimed vertices: 960 bytes of positions + 40 faces' 480 are over 1000 at parse.
    let mut big = String::from("OFF\n40 40 0\n");
    for i in 0..40 {
        big.push_str(&format!("{i} 0 0\n"));
    }
    for _ in 0..40 {
        big.push_str("3 0 1 2\n");
    }
    let e = load_mesh_bytes_within(big.as_bytes(), MeshFormat::Off, "big.off", &tiny).unwrap_err();
    let MeshErrorKind::Budget { source } = &e.kind else {
        panic!("{e}")
    };
    assert_eq!(source.site, Site::MeshFile);
    let s = e.to_string();
    assert!(s.starts_with("big.off: "), "{s}");
    assert_mentions(&s, &["40 vertices", "simplify the mesh"]);
    let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let e =
        load_mesh_bytes_within(ply, MeshFormat::Ply, "t.ply", &MemoryBudget::new(100)).unwrap_err();
    assert!(
        matches!(&e.kind, MeshErrorKind::Budget { source } if source.site == Site::MeshFile),
        "{e}"
    );
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let e =
        load_mesh_bytes_within(obj, MeshFormat::Obj, "t.obj", &MemoryBudget::new(100)).unwrap_err();
    assert!(
        e.to_string().starts_with("t.obj: over the memory budget"),
        "{e}"
    );
    // All of them load within the default budget.
    for (bytes, f) in [
        (&off[..], MeshFormat::Off),
        (&ply[..], MeshFormat::Ply),
        (&obj[..], MeshFormat::Obj),
    ] {
        assert!(load_mesh_bytes_within(bytes, f, "ok", &MemoryBudget::default()).is_ok());
    }
}

/// The palm neighbourhood's estimate is what `palm_neighbourhood` makes (samples, the
/// unperturbed pose, the 16 retreats); a picture over the budget is refused by its size check.
#[test]
fn palm_samples_and_picture_estimates() {
    use graspdb_builder::adjustment::palm::{palm_neighbourhood, palm_neighbourhood_bytes};
    use graspdb_builder::adjustment::PalmSample;
    let params = graspdb_schema::params::AdjustmentParams {
        palm_samples: 1000,
        ..Default::default()
    };
    let hood = palm_neighbourhood(&params, &nalgebra::Vector3::z());
    assert_eq!(
        palm_neighbourhood_bytes(&params),
        (hood.len() * std::mem::size_of::<PalmSample>()) as u64
    );
    use graspdb_builder::scene::raster::check_size;
    use graspdb_builder::scene::SceneError;
    assert!(check_size(4096, 4096, 2).is_ok());
    let e = check_size(8192, 8192, 2).unwrap_err();
    assert!(
        matches!(&e, SceneError::Budget(b) if b.site == Site::Picture),
        "{e}"
    );
    assert!(e.to_string().contains("smaller --size"), "{e}");
}
