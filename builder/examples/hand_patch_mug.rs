//! What the hand patch's shape index does to the paper mug and to a fitting cylinder: the
//! matching stage (`match_object`, default filters ΔS = 0.3, keep 1/3) run with the hand
//! patch's Si as the paper computes it (quadric fit of all M = 8 circles) and, as an
//! experiment only, with the Si of a fit of the inner circles (r ≤ R/2, i.e. the palmar face of
//! the contact phalanx). Nothing here changes the pipeline: the experiment replaces the
//! hand descriptor's `shape_index` in a copy, the frame and the circles stay the paper's.
//!
//! For the mug (`../shared/data/meshes/mug_laas_move3d.off`, scaled to a longest side of
//! 0.30 m, 1000 samples, the CLI's seed) it prints the Si distribution of the samples near the
//! top ring ("rim": z above 90 % of the height) and how many placements fall there; for the
//! cylinder (radius 1/κmax of the hand patch, 0.25 m long) how many side samples survive.
//!
//! `cargo run --release -p graspdb-builder --example hand_patch_mug [mesh] [preshape]`
//! (run from the workspace root; needs `../shared` unless a mesh is given).

use graspdb_builder::descriptor::patch::{describe_patch, describe_samples, DescriptorParams};
use graspdb_builder::descriptor::quadric::{Curvatures, Quadric};
use graspdb_builder::descriptor::shape_index::shape_index;
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::hand::hand_mesh::hand_mesh;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::matching::match_object;
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::mesh::primitives::cylinder;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::testdata::shared_file;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::{HandModel, PatchDescriptor};

type BoxError = Box<dyn std::error::Error>;

fn describe_all(mesh: &SurfaceMesh, params: &BuildParameters) -> Vec<PatchDescriptor> {
    let samples = sample_vertices(mesh, params.sampling.samples as usize, params.sampling.seed);
    describe_samples(mesh, &samples, &DescriptorParams::from(&params.geodesic))
        .into_iter()
        .filter_map(Result::ok)
        .collect()
}

/// Counts of a match: (pruned by Si, pruned by Sd, scored, placements satisfying `region`).
fn run(
    hand: &PatchDescriptor,
    objects: &[PatchDescriptor],
    params: &BuildParameters,
    region: &dyn Fn(&PatchDescriptor) -> bool,
) -> Result<(usize, usize, usize, usize, usize), BoxError> {
    let out = match_object(hand, objects, &params.matching)?;
    let in_region = |n: usize| {
        out.placements
            .iter()
            .take(n)
            .filter(|p| objects.get(p.sample as usize).is_some_and(region))
            .count()
    };
    Ok((
        out.pruned_by_shape_index,
        out.pruned_by_symmetry,
        out.scored,
        in_region(10),
        in_region(usize::MAX),
    ))
}

fn main() -> Result<(), BoxError> {
    let mesh_path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .or_else(|| shared_file("meshes/mug_laas_move3d.off"))
        .ok_or("no mesh given and ../shared/data/meshes/mug_laas_move3d.off is absent")?;
    let preshape = std::env::args()
        .nth(2)
        .unwrap_or_else(|| "paper_closed".to_string());
    let params = BuildParameters::default();
    let hand_path = "data/hands/sah.toml";
    let model = HandModel::from_toml_str(&std::fs::read_to_string(hand_path)?, hand_path)?;
    let kin = HandKinematics::new(&model)?;
    let joints = kin.preshape(&preshape)?;
    let hm = hand_mesh(&kin, &joints, params.hand_mesh.grid_spacing)?;
    let dp = DescriptorParams::from(&params.geodesic);
    let topo = MeshTopology::new(&hm.mesh);
    let mut fm = FastMarching::new(hm.mesh.vertex_count());
    let described = describe_patch(&hm.mesh, &topo, &mut fm, hm.contact_vertex, &dp, true)?;
    let paper = described.descriptor.clone();

    // Inner-circle refit: circles 1..M/2 in the descriptor's own frame.
    let upto = (dp.circles / 2).max(2);
    let [o, f0, f1, f2] = [
        paper.position,
        paper.frame[0],
        paper.frame[1],
        paper.frame[2],
    ];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let pts = described
        .circles
        .points
        .iter()
        .take(upto)
        .flatten()
        .map(|q| {
            let r = [q.x - o[0], q.y - o[1], q.z - o[2]];
            [dot(r, f0), dot(r, f1), dot(r, f2)]
        });
    let scale = dp.radius * upto as f64 / dp.circles as f64;
    let inner = Quadric::fit(pts, scale)
        .map(|q| Curvatures::from_quadric(&q, scale))
        .ok_or("inner-circle fit is degenerate")?;
    let mut inner_hand = paper.clone();
    inner_hand.shape_index = shape_index(&inner);
    println!(
        "hand {preshape}: paper fit κ [{:+.1}, {:+.1}] Si {:+.3}; inner {upto} circles κ [{:+.1}, {:+.1}] Si {:+.3}",
        paper.kappa_min,
        paper.kappa_max,
        paper.shape_index,
        inner.kappa_min,
        inner.kappa_max,
        inner_hand.shape_index
    );

    // The mug.
    let mut mug = load_mesh(&mesh_path)?.mesh;
    scale_to_longest_side(&mut mug, 0.30);
    let (zmin, zmax) = mug
        .positions
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.z), b.max(p.z))
        });
    let rim_z = zmin + 0.9 * (zmax - zmin);
    let objects = describe_all(&mug, &params);
    let rim = |d: &PatchDescriptor| d.position[2] > rim_z;
    let mut rim_si: Vec<f64> = objects
        .iter()
        .filter(|d| rim(d))
        .map(|d| d.shape_index)
        .collect();
    rim_si.sort_by(f64::total_cmp);
    let q = |f: f64| {
        rim_si
            .get(((rim_si.len() as f64 - 1.0) * f).round().max(0.0) as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    println!(
        "mug {}: z in [{zmin:.3}, {zmax:.3}], {} samples described, {} near the top ring (z > {rim_z:.3}); their Si quartiles {:+.2} / {:+.2} / {:+.2} / {:+.2} / {:+.2}",
        mesh_path.display(),
        objects.len(),
        rim_si.len(),
        q(0.0),
        q(0.25),
        q(0.5),
        q(0.75),
        q(1.0)
    );
    let within = |h: f64| rim_si.iter().filter(|s| (*s - h).abs() <= 0.3).count();
    for (label, hand) in [("paper fit", &paper), ("inner-circle fit", &inner_hand)] {
        let (si, sd, scored, top10, all) = run(hand, &objects, &params, &rim)?;
        println!(
            "  {label:<17} Si_h {:+.3}: pruned Si {si} / Sd {sd} / scored {scored}; rim samples passing the QSD filter {}; rim placements top10 {top10}, all {all}",
            hand.shape_index,
            within(hand.shape_index)
        );
    }

    // Which hand Si would reach the rim: the same match with Si_h swept over [−0.9, 0.9].
    let mut hist = [0usize; 20];
    for d in &objects {
        if d.shape_index.is_finite() {
            let b = (((d.shape_index + 1.0) * 10.0).floor() as usize).min(19);
            if let Some(slot) = hist.get_mut(b) {
                *slot += 1;
            }
        }
    }
    println!("  mug Si histogram (bins of 0.1 from −1): {hist:?}");
    println!(
        "  sweep of Si_h (ΔS 0.3): Si_h  pruned-by-Si  scored  rim-samples-passing-QSD  rim-placements(all)"
    );
    for i in -9..=9 {
        let mut h = paper.clone();
        h.shape_index = 0.1 * i as f64;
        let (si, _, scored, _, all) = run(&h, &objects, &params, &rim)?;
        println!(
            "    {:+.1}  {si:4}  {scored:4}  {:3}  {all:3}",
            h.shape_index,
            within(h.shape_index)
        );
    }

    // Where the rim is lost: the symmetry filter off (keep every QSD survivor).
    let mut no_sym = params.clone();
    no_sym.matching.symmetry_keep = 1.0;
    for si_h in [paper.shape_index, inner_hand.shape_index, 0.7] {
        let mut h = paper.clone();
        h.shape_index = si_h;
        let (si, _, scored, top10, all) = run(&h, &objects, &no_sym, &rim)?;
        let out = match_object(&h, &objects, &no_sym.matching)?;
        let best_rim = out
            .placements
            .iter()
            .position(|p| objects.get(p.sample as usize).is_some_and(rim));
        println!(
            "  symmetry filter off, Si_h {si_h:+.3}: pruned Si {si}, scored {scored}; rim placements top10 {top10}, all {all}; best rim rank {best_rim:?}"
        );
    }

    // The symmetry filter's cut against the rim samples' Sd, at Si_h = +0.7.
    let survivors: Vec<&PatchDescriptor> = objects
        .iter()
        .filter(|d| (d.shape_index - 0.7).abs() <= params.matching.shape_index_tolerance)
        .collect();
    let mut sds: Vec<f64> = survivors.iter().map(|d| d.symmetry_distance).collect();
    sds.sort_by(f64::total_cmp);
    let keep = ((sds.len() as f64) * params.matching.symmetry_keep).ceil() as usize;
    let cut = sds.get(keep.saturating_sub(1)).copied().unwrap_or(f64::NAN);
    let mut rim_sd: Vec<f64> = survivors
        .iter()
        .filter(|d| rim(d))
        .map(|d| d.symmetry_distance)
        .collect();
    rim_sd.sort_by(f64::total_cmp);
    println!(
        "  Si_h +0.7: {} QSD survivors, the kept third has Sd ≤ {cut:.4}; the {} rim survivors have Sd {:.4} … {:.4} (median {:.4})",
        sds.len(),
        rim_sd.len(),
        rim_sd.first().copied().unwrap_or(f64::NAN),
        rim_sd.last().copied().unwrap_or(f64::NAN),
        rim_sd.get(rim_sd.len() / 2).copied().unwrap_or(f64::NAN)
    );

    // A cylinder of the hand patch's curl radius.
    let r = (1.0 / paper.kappa_max.max(1.0)).clamp(0.015, 0.2);
    let cyl = cylinder(
        r,
        0.25,
        ((std::f64::consts::TAU * r / 0.002) as usize).max(48),
        125,
    );
    let objects = describe_all(&cyl, &params);
    // Side samples: more than 5 mm from both caps.
    let side = |d: &PatchDescriptor| d.position[2] > 0.005 && d.position[2] < 0.245;
    let sides = objects.iter().filter(|d| side(d)).count();
    println!(
        "cylinder r {:.1} mm: {} samples, {sides} on the side",
        r * 1e3,
        objects.len()
    );
    for (label, hand) in [("paper fit", &paper), ("inner-circle fit", &inner_hand)] {
        let (si, sd, scored, top10, all) = run(hand, &objects, &params, &side)?;
        println!(
            "  {label:<17} Si_h {:+.3}: pruned Si {si} / Sd {sd} / scored {scored}; side placements top10 {top10}, all {all}",
            hand.shape_index
        );
    }
    Ok(())
}
