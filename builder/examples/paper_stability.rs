//! The paper's §VI experiment: the elephant, horse and mug scaled to a longest side of 30 cm,
//! each with the SAH `paper_closed` and `paper_open` preshapes; the whole pipeline
//! (`pipeline::plan_object`, default parameters, the paper's sample counts: 1000 points on the
//! elephant and the mug, 700 on the horse), then a table of how many of the top 50 placements
//! give penetration-free and stable grasps, and where each stable grasp lies.
//!
//! "Where" is the centroid of the grasp's contacts in the object's bounding box, normalised to
//! [0, 1]³, and a body-part label from coarse regions of that box read off the meshes'
//! silhouettes (elephant: y up, legs below 30 % of the height, head with ears and trunk in
//! front x > 60 % and above 55 %; horse: z up, legs below 45 %, neck and head at y > 60 % and
//! z > 55 %; mug: axis z with the opening at +z, handle at x > 82 %, rim above 85 %, base below
//! 15 %). The labels are a heuristic of this example, not part of the pipeline.
//!
//! `cargo run --release -p graspdb-builder --example paper_stability` (needs `../shared`).

use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_builder::pipeline::plan_object;
use graspdb_schema::params::BuildParameters;
use graspdb_schema::HandModel;

type Labeller = fn([f64; 3]) -> &'static str;

fn elephant(p: [f64; 3]) -> &'static str {
    if p[1] < 0.3 {
        "leg"
    } else if p[0] > 0.6 && p[1] > 0.55 {
        "head (ear/trunk)"
    } else {
        "body"
    }
}

fn horse(p: [f64; 3]) -> &'static str {
    if p[2] < 0.45 {
        "leg"
    } else if p[1] > 0.6 && p[2] > 0.55 {
        "neck/head"
    } else {
        "body"
    }
}

fn mug(p: [f64; 3]) -> &'static str {
    if p[0] > 0.82 {
        "handle"
    } else if p[2] > 0.85 {
        "rim"
    } else if p[2] < 0.15 {
        "base"
    } else {
        "side"
    }
}

fn bbox(mesh: &SurfaceMesh) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in &mesh.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/hands/sah.toml");
    let model = HandModel::from_toml_str(&std::fs::read_to_string(path)?, path)?;
    let kin = HandKinematics::new(&model)?;
    let objects: [(&str, u32, Labeller); 3] = [
        ("elephant_cgal.off", 1000, elephant),
        ("horse_gatech.ply", 700, horse),
        ("mug_laas_move3d.off", 1000, mug),
    ];
    println!(
        "| object | preshape | placements | tried | penetration-free | stable | stable grasps: rank (ε) part |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (file, samples, label) in objects {
        let Some(mesh_path) = graspdb_fixtures::shared_data::shared_file(&format!("meshes/{file}"))
        else {
            continue;
        };
        let mut mesh = graspdb_builder::mesh::io::load_mesh(&mesh_path)?.mesh;
        graspdb_builder::mesh::scale::scale_to_longest_side(&mut mesh, 0.3);
        let (lo, hi) = bbox(&mesh);
        for preshape in ["paper_closed", "paper_open"] {
            let mut params = BuildParameters::default();
            params.sampling.samples = samples;
            let t = std::time::Instant::now();
            let plan = plan_object(&mesh, &kin, preshape, &params, &Default::default())?;
            let secs = t.elapsed().as_secs_f64();
            let tried = plan
                .placements
                .len()
                .min(params.matching.top_candidates as usize);
            let mut stable: Vec<_> = plan.grasps.iter().filter(|g| g.stable).collect();
            stable.sort_by_key(|g| g.placement_rank);
            let parts: Vec<String> = stable
                .iter()
                .map(|g| {
                    let n = g.contacts.len().max(1) as f64;
                    let mut c = [0.0; 3];
                    for p in &g.contacts {
                        for (ck, pk) in c.iter_mut().zip(p.point) {
                            *ck += pk / n;
                        }
                    }
                    let u: [f64; 3] =
                        std::array::from_fn(|k| (c[k] - lo[k]) / (hi[k] - lo[k]).max(1e-12));
                    format!(
                        "#{} ({:.3}) {} [{:.2}, {:.2}, {:.2}]",
                        g.placement_rank + 1,
                        g.epsilon,
                        label(u),
                        u[0],
                        u[1],
                        u[2]
                    )
                })
                .collect();
            let why = if stable.is_empty() {
                format!(" — {}", plan.reasons.first().map_or("", |r| r.as_str()))
            } else {
                String::new()
            };
            println!(
                "| {} | {preshape} | {} | {tried} | {} | {} | {}{why} |",
                file,
                plan.placements.len(),
                plan.grasps.len(),
                stable.len(),
                parts.join("; ")
            );
            eprintln!(
                "{file} {preshape}: {secs:.1} s; {}",
                plan.reasons.join("; ")
            );
        }
    }
    Ok(())
}
