//! Final configuration benchmarks.
//!
//! - `epsilon/N`: the Ferrari–Canny ε hull alone for N contacts on the unit sphere.
//! - `per_candidate/OBJECT`: the whole final configuration of one placement (palm adjustment,
//!   finger adjustment, whole-hand penetration check, contacts, ε) with the SAH
//!   `paper_closed` preshape and the default parameters, over the object's top 12 placements
//!   from matching (150 descriptor samples), run one after the other on one thread; criterion's
//!   throughput reports the time per candidate. Objects: a generated cylinder (r 30 mm,
//!   h 160 mm), the demo mug (`data/objects/demo_mug.ply`) and, when `../shared` exists, the
//!   paper's mug (`mug_laas_move3d.off` scaled to 30 cm).
//! - `per_candidate_1_contact_per_link/OBJECT`: the same with `contacts_per_link = 1` (half the
//!   contacts, so a much smaller wrench hull).
//! - `palm_only/OBJECT`: the palm adjustment alone over the same candidates, to split the cost.
//! - `epsilon_of_grasps/{subset_hull,whole_hull}/OBJECT`: ε alone of the contacts that the
//!   final configuration of those candidates found (the grasps that reach ε), by the
//!   output-sensitive subset hull that the pipeline uses and by the whole hull of every
//!   wrench (the method before it): the same values, in the same run.
//!
//! `cargo bench -p graspdb-builder --bench final_configuration -- --warm-up-time 1
//! --measurement-time 5 per_candidate`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use graspdb_builder::adjustment::{adjust_palm, palm_neighbourhood, HandStructure, PalmStart};
use graspdb_builder::collision::ObjectModel;
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::{contact_pairs, friction_model};
use graspdb_builder::pipeline::{
    describe_hand_patch, describe_object, final_configuration, Candidate,
};
use graspdb_builder::stability::{
    epsilon_l1, epsilon_l1_full_hull, grasp_quality, primitive_wrenches, FrictionModel,
    StabilityError, Wrench,
};
use graspdb_schema::grasp::HandPlacement;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::HandModel;
use nalgebra::{Point3, Vector3};
use std::hint::black_box;

/// `n` contacts spread over the unit sphere (a Fibonacci lattice), outward normals.
fn sphere_contacts(n: usize) -> Vec<(Point3<f64>, Vector3<f64>)> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let t = golden * i as f64;
            let v = Vector3::new(r * t.cos(), r * t.sin(), z);
            (Point3::from(v), v)
        })
        .collect()
}

fn epsilon(c: &mut Criterion) {
    let model = FrictionModel {
        mu: 0.5,
        edges: 8,
        torque_scale: 1.0,
        centre: Point3::origin(),
    };
    let mut g = c.benchmark_group("epsilon");
    for n in [6usize, 12, 24] {
        let contacts = sphere_contacts(n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &contacts, |b, contacts| {
            b.iter(|| grasp_quality(black_box(contacts), &model).unwrap())
        });
    }
    g.finish();
}

/// One object ready for the final configuration: its collision model and matched placements
/// with their pivots and retreat directions.
struct Prepared {
    name: &'static str,
    object: ObjectModel,
    placements: Vec<(HandPlacement, Point3<f64>, Vector3<f64>)>,
}

const PRESHAPE: &str = "paper_closed";

fn params() -> BuildParameters {
    let mut p = BuildParameters::default();
    p.sampling.samples = 150;
    p.matching.top_candidates = 12;
    p
}

fn prepare(
    name: &'static str,
    mesh: &SurfaceMesh,
    kin: &HandKinematics,
    params: &BuildParameters,
) -> Prepared {
    let (hand, _) = describe_hand_patch(kin, PRESHAPE, params, &Default::default()).unwrap();
    let descriptors = describe_object(mesh, params, &Default::default()).unwrap();
    let matched =
        graspdb_builder::matching::match_object(&hand, &descriptors, &params.matching).unwrap();
    let placements = matched
        .placements
        .iter()
        .take(params.matching.top_candidates as usize)
        .filter_map(|p| {
            let d = descriptors.get(p.sample as usize)?;
            Some((
                p.clone(),
                Point3::from(d.position),
                Vector3::from(d.frame[2]),
            ))
        })
        .collect();
    Prepared {
        name,
        object: ObjectModel::new(mesh, params.adjustment.surface_spacing).unwrap(),
        placements,
    }
}

fn objects(kin: &HandKinematics, params: &BuildParameters) -> Vec<Prepared> {
    let mut out = vec![prepare(
        "cylinder",
        &graspdb_fixtures::analytic_meshes::cylinder(0.03, 0.16, 72, 48),
        kin,
        params,
    )];
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/objects/demo_mug.ply");
    let mug = graspdb_builder::mesh::io::load_mesh(std::path::Path::new(demo))
        .unwrap()
        .mesh;
    out.push(prepare("demo_mug", &mug, kin, params));
    if let Some(path) = graspdb_fixtures::shared_data::shared_file("meshes/mug_laas_move3d.off") {
        let mut m = graspdb_builder::mesh::io::load_mesh(&path).unwrap().mesh;
        graspdb_builder::mesh::scale::scale_to_longest_side(&mut m, 0.3);
        out.push(prepare("paper_mug", &m, kin, params));
    }
    out
}

fn per_candidate(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let model = HandModel::from_toml_str(&std::fs::read_to_string(path).unwrap(), path).unwrap();
    let kin = HandKinematics::new(&model).unwrap();
    let structure = HandStructure::new(kin.model()).unwrap();
    let joints = kin.preshape(PRESHAPE).unwrap();
    let params = params();
    let prepared = objects(&kin, &params);
    let mut one_per_link = params.clone();
    one_per_link.stability.contacts_per_link = 1;
    for (group, params) in [
        ("per_candidate", &params),
        ("per_candidate_1_contact_per_link", &one_per_link),
    ] {
        let mut g = c.benchmark_group(group);
        g.sample_size(10);
        for p in &prepared {
            let candidates: Vec<Candidate<'_>> = p
                .placements
                .iter()
                .enumerate()
                .map(|(rank, (pl, pivot, retreat))| Candidate {
                    placement: pl,
                    rank: rank as u32,
                    pivot: *pivot,
                    retreat: *retreat,
                })
                .collect();
            g.throughput(Throughput::Elements(candidates.len() as u64));
            g.bench_function(BenchmarkId::from_parameter(p.name), |b| {
                b.iter(|| {
                    for cand in &candidates {
                        let r = final_configuration(
                            &kin,
                            &structure,
                            &p.object,
                            (PRESHAPE, &joints),
                            cand,
                            params,
                            &Default::default(),
                        );
                        black_box(r.ok());
                    }
                })
            });
        }
        g.finish();
    }
    // ε alone, of the grasps those candidates reach, by both hull methods.
    let mut g = c.benchmark_group("epsilon_of_grasps");
    g.sample_size(10);
    for p in &prepared {
        let wrench_sets: Vec<_> = p
            .placements
            .iter()
            .enumerate()
            .filter_map(|(rank, (pl, pivot, retreat))| {
                let cand = Candidate {
                    placement: pl,
                    rank: rank as u32,
                    pivot: *pivot,
                    retreat: *retreat,
                };
                let grasp = final_configuration(
                    &kin,
                    &structure,
                    &p.object,
                    (PRESHAPE, &joints),
                    &cand,
                    &params,
                    &Default::default(),
                )
                .ok()?;
                let model = friction_model(&params, &p.object);
                primitive_wrenches(&contact_pairs(&grasp.contacts), &model).ok()
            })
            .filter(|w| w.len() >= 7)
            .collect();
        if wrench_sets.is_empty() {
            continue;
        }
        for (w, (a, b)) in wrench_sets.iter().map(|w| {
            (
                w.len(),
                (epsilon_l1(w).unwrap(), epsilon_l1_full_hull(w).unwrap()),
            )
        }) {
            println!("{}: {w} wrenches, ε subset {a:.6e}, whole {b:.6e}", p.name);
        }
        g.throughput(Throughput::Elements(wrench_sets.len() as u64));
        type Method = fn(&[Wrench]) -> Result<f64, StabilityError>;
        for (method, f) in [
            ("subset_hull", epsilon_l1 as Method),
            ("whole_hull", epsilon_l1_full_hull as Method),
        ] {
            g.bench_function(BenchmarkId::new(method, p.name), |b| {
                b.iter(|| {
                    for w in &wrench_sets {
                        black_box(f(black_box(w)).ok());
                    }
                })
            });
        }
    }
    g.finish();
    let mut g = c.benchmark_group("palm_only");
    g.sample_size(10);
    for p in &prepared {
        g.throughput(Throughput::Elements(p.placements.len() as u64));
        g.bench_function(BenchmarkId::from_parameter(p.name), |b| {
            b.iter(|| {
                for (pl, pivot, retreat) in &p.placements {
                    let hood = palm_neighbourhood(&params.adjustment, retreat);
                    let start = PalmStart {
                        pose: pl.pose.to_isometry().unwrap(),
                        pivot: *pivot,
                        joints: &joints,
                    };
                    black_box(adjust_palm(
                        &kin,
                        &structure,
                        &p.object,
                        &start,
                        &hood,
                        &params.adjustment,
                    ));
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, epsilon, per_candidate);
criterion_main!(benches);
