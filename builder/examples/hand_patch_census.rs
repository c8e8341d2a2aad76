//! Where an imported hand's placements go, filter by filter (issue 13's measurements): for
//! each hand file and preshape, the hand patch (Si, κmin, κmax, Sd, the contact vertex and
//! normal), then on each object how many of the described samples survive the QSD filter,
//! the symmetry filter and Ds ranking, how the top candidates end in the final configuration,
//! the stable count and the best ε. Default build parameters, objects at the size of their
//! files.
//!
//! `cargo run --release -p graspdb-builder --example hand_patch_census -- HAND.toml... --
//! OBJECT...` (the objects after a lone `--`; default: the YCB banana and bleach bottle in
//! `../shared/data/meshes`). Environment: `CENSUS_LINKS=1` also lists, for the 8 best
//! placements, the links that penetrate the object at the matched pose; `CENSUS_SCAN=N`
//! replaces the census by a scan of N hand-mesh vertices as patch centres (see [`scan`]), and
//! `CENSUS_FULL=P` runs the whole plan from every scanned centre that keeps at least P
//! placements on every object. A diagnostic: it asserts nothing (the tests do).

use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::pipeline::{
    describe_hand_patch, describe_object, plan_with_descriptors, Described,
};
use graspdb_schema::params::BuildParameters;
use graspdb_schema::HandModel;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let split = args.iter().position(|a| a == "--").unwrap_or(args.len());
    let hands = &args[..split];
    let mut objects: Vec<PathBuf> = args.iter().skip(split + 1).map(PathBuf::from).collect();
    if objects.is_empty() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/meshes");
        objects = vec![
            dir.join("banana_ycb011.obj"),
            dir.join("bleach_bottle_ycb021.obj"),
        ];
    }
    let params = BuildParameters::default();
    let meshes: Vec<_> = objects
        .iter()
        .map(|p| {
            let mesh = load_mesh(p)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
                .mesh;
            let d = describe_object(&mesh, &params, &Default::default()).unwrap();
            (
                p.file_stem().unwrap().to_string_lossy().to_string(),
                mesh,
                d,
            )
        })
        .collect();
    for (name, _, d) in &meshes {
        let mut hist = [0usize; 10];
        for x in d {
            let b = (((x.shape_index + 1.0) / 0.2).floor() as isize).clamp(0, 9) as usize;
            hist[b] += 1;
        }
        println!(
            "{name}: {} described; Si histogram [-1,1] by 0.2: {hist:?}",
            d.len()
        );
    }
    if let Ok(n) = std::env::var("CENSUS_SCAN") {
        for file in hands {
            scan(file, n.parse().unwrap_or(300), &meshes, &params);
        }
        return;
    }
    for file in hands {
        let text = std::fs::read_to_string(file).unwrap();
        let model = HandModel::from_toml_str(&text, file).unwrap();
        let kin = HandKinematics::new(&model).unwrap();
        for p in &model.preshapes {
            let (hd, hm) = match describe_hand_patch(&kin, &p.name, &params, &Default::default()) {
                Ok(x) => x,
                Err(e) => {
                    println!("{file} {}: hand patch: {e}", p.name);
                    continue;
                }
            };
            println!(
                "{} {}: hand patch Si {:+.3} κ [{:+.1}, {:+.1}] Sd {:.3} umbilic {} at {:?} n {:?} (mesh {} vertices, {} dropped components)",
                model.name,
                p.name,
                hd.shape_index,
                hd.kappa_min,
                hd.kappa_max,
                hd.symmetry_distance,
                hd.umbilic,
                hd.position.map(|v| (v * 1e4).round() / 1e4),
                hd.frame[2].map(|v| (v * 1e3).round() / 1e3),
                hm.mesh.vertex_count(),
                hm.dropped_components,
            );
            for (name, mesh, d) in &meshes {
                let t = std::time::Instant::now();
                let input = Described {
                    mesh,
                    descriptors: d,
                    hand_patch: &hd,
                    kin: &kin,
                    preshape: &p.name,
                };
                let plan = plan_with_descriptors(&input, &params, &Default::default()).unwrap();
                let m = graspdb_builder::matching::match_object(&hd, d, &params.matching).unwrap();
                let stable: Vec<_> = plan.grasps.iter().filter(|g| g.stable).collect();
                let best = plan
                    .grasps
                    .iter()
                    .map(|g| g.epsilon)
                    .fold(f64::NAN, f64::max);
                println!(
                    "  {name}: pruned Si {} / Sd {} / scored {} / placements {}; finished {}; grasps {} stable {} best ε {:.4} ({:.1} s)",
                    m.pruned_by_shape_index,
                    m.pruned_by_symmetry,
                    m.scored,
                    plan.placements.len(),
                    plan.timings.candidates,
                    plan.grasps.len(),
                    stable.len(),
                    best,
                    t.elapsed().as_secs_f64()
                );
                for r in &plan.reasons {
                    println!("    {r}");
                }
                if std::env::var("CENSUS_LINKS").is_ok() {
                    links_in_the_way(&kin, mesh, &plan.placements, &p.name, &params);
                }
            }
        }
    }
}

/// `CENSUS_SCAN=N`: instead of the census, describe the hand patch at N vertices of each
/// preshape's hand mesh that face the contact zone's palmar direction (cos ≥ 0.5), and print
/// each one's Si, its nearest link (and the point in that link's frame), and how many
/// placements matching keeps on each object: where on the hand a patch would match.
fn scan(
    file: &str,
    n: usize,
    meshes: &[(
        String,
        graspdb_builder::mesh::SurfaceMesh,
        Vec<graspdb_schema::PatchDescriptor>,
    )],
    params: &BuildParameters,
) {
    use graspdb_builder::descriptor::patch::{describe_patch, DescriptorParams};
    use graspdb_builder::geodesic::fast_marching::FastMarching;
    use graspdb_builder::geodesic::topology::MeshTopology;
    use graspdb_builder::hand::superellipsoid::PosedSuperellipsoid;
    let text = std::fs::read_to_string(file).unwrap();
    let model = HandModel::from_toml_str(&text, file).unwrap();
    let kin = HandKinematics::new(&model).unwrap();
    let structure = graspdb_builder::adjustment::HandStructure::new(&model).unwrap();
    for p in &model.preshapes {
        let joints = kin.preshape(&p.name).unwrap();
        let hm = graspdb_builder::hand::hand_mesh::hand_mesh(
            &kin,
            &joints,
            params.hand_mesh.grid_spacing,
        )
        .unwrap();
        let (_, palmar) = graspdb_builder::hand::contact_zone::anchor(&kin, &joints);
        let topo = MeshTopology::new(&hm.mesh);
        let mut fm = FastMarching::new(hm.mesh.vertex_count());
        let dp = DescriptorParams::from(&params.geodesic);
        let bodies = kin.bodies(&joints);
        let poses = kin.link_poses(&joints);
        let verts = graspdb_builder::mesh::sampling::sample_vertices(&hm.mesh, n, 7);
        println!("{} {}:", model.name, p.name);
        for v in verts {
            let nrm = hm.mesh.normals[v as usize];
            if nrm.dot(&palmar) < 0.5 {
                continue;
            }
            let Ok(d) =
                describe_patch(&hm.mesh, &topo, &mut fm, v, &dp, true).map(|x| x.descriptor)
            else {
                continue;
            };
            let pos = hm.mesh.positions[v as usize];
            let (link, _) = bodies
                .iter()
                .map(|b| {
                    (
                        b.link,
                        PosedSuperellipsoid::new(&b.shape, &b.pose).radial_distance(&pos),
                    )
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            // Only the contact zone's link and the fingers' links: the rest of the hand (a
            // forearm, a wrist) is not where a grasp is matched.
            if model.links[link as usize].name != model.contact_zone.link
                && structure
                    .palm_links
                    .get(link as usize)
                    .copied()
                    .unwrap_or(true)
            {
                continue;
            }
            let local = poses[link as usize].inverse() * pos;
            let mut counts = Vec::new();
            for (_, _, od) in meshes {
                let m = graspdb_builder::matching::match_object(&d, od, &params.matching).unwrap();
                counts.push(m.placements.len());
            }
            let mut finished = Vec::new();
            let full = std::env::var("CENSUS_FULL")
                .ok()
                .and_then(|s| s.parse::<usize>().ok());
            if full.is_some_and(|min| counts.iter().all(|&c| c >= min)) {
                for (_, mesh, od) in meshes {
                    let input = Described {
                        mesh,
                        descriptors: od,
                        hand_patch: &d,
                        kin: &kin,
                        preshape: &p.name,
                    };
                    let plan = plan_with_descriptors(&input, params, &Default::default()).unwrap();
                    let stable = plan.grasps.iter().filter(|g| g.stable).count();
                    let best = plan.grasps.iter().map(|g| g.epsilon).fold(0.0, f64::max);
                    finished.push(format!(
                        "{stable} stable of {} grasps, best ε {best:.4}",
                        plan.grasps.len()
                    ));
                }
            }
            println!(
                "  v {v} Si {:+.2} C {:5.1} link {} at [{:.4}, {:.4}, {:.4}] placements {:?} {finished:?}",
                d.shape_index,
                d.curvedness,
                model.links[link as usize].name,
                local.x,
                local.y,
                local.z,
                counts
            );
        }
    }
}

/// `CENSUS_LINKS=1`: for the 8 best placements, the links whose bodies penetrate the object by
/// more than the free threshold at the matched pose, in the preshape (mm): what the palm
/// adjustment has to clear.
fn links_in_the_way(
    kin: &HandKinematics,
    mesh: &graspdb_builder::mesh::SurfaceMesh,
    placements: &[graspdb_schema::HandPlacement],
    preshape: &str,
    params: &BuildParameters,
) {
    use graspdb_builder::adjustment::ArticulatedHand;
    let object =
        graspdb_builder::collision::ObjectModel::new(mesh, params.adjustment.surface_spacing)
            .unwrap();
    let joints = kin.preshape(preshape).unwrap();
    let tol = graspdb_builder::adjustment::free_threshold(&params.adjustment);
    for p in placements.iter().take(8) {
        let pose = p.pose.to_isometry().unwrap();
        let mut deep: std::collections::BTreeMap<String, f64> = Default::default();
        for b in kin.root_bodies(&joints) {
            let d = graspdb_builder::collision::body_penetration(&object, &b.moved(&pose), 1.0);
            if d > tol {
                let e = deep
                    .entry(kin.model().links[b.link as usize].name.clone())
                    .or_default();
                *e = e.max(d * 1e3);
            }
        }
        let deep: Vec<String> = deep.iter().map(|(l, d)| format!("{l} {d:.1}")).collect();
        println!(
            "      sample {} Ds {:.2}: {}",
            p.sample,
            p.dissimilarity,
            deep.join(", ")
        );
    }
}
