//! `graspdb inspect`: the descriptor of one patch (its geodesic circles, QSD and Sd), and
//! optionally the whole truncated geodesic distance field.

use crate::out::outln;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use graspdb_builder::descriptor::{describe_patch, DescriptorParams};
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_schema::params::GeodesicParams;
use serde_json::json;

/// Describe one surface patch of a mesh.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: crate::mesh_args::MeshFile,
    /// Index of the centre vertex in the welded mesh.
    #[arg(long, value_name = "I")]
    pub vertex: u32,
    /// Outer geodesic radius R (m); default 0.03.
    #[arg(long, value_name = "R")]
    pub radius: Option<f64>,
    /// Print JSON: {"vertex", "position", "normal", "kappa_min", "kappa_max", "shape_index",
    /// "curvedness", "symmetry_distance", "circles": [{"radius", "points", "normals"}]}, plus
    /// "object_scale".
    #[arg(long)]
    pub json: bool,
    /// Write one line per vertex, "x y z d", with d = inf beyond the radius.
    #[arg(long, value_name = "FILE")]
    pub distances: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let load = args.input.scale.load_options()?;
    let loaded = graspdb_app::input::load_object(&args.input.mesh, &load)?.prepared;
    for w in &loaded.warnings {
        tracing::warn!("{}: {w}", args.input.mesh.display());
    }
    let (mesh, object_scale) = (loaded.mesh, loaded.object_scale);
    let defaults = GeodesicParams::default();
    let params = DescriptorParams {
        radius: args.radius.unwrap_or(defaults.radius),
        ..DescriptorParams::from(&defaults)
    };
    // One patch: the topology and one marching workspace, sized by the mesh.
    graspdb_builder::descriptor::patch::check_describe(&mesh, 1, &params, &load.budget)
        .with_context(|| args.input.mesh.display().to_string())?;
    let topo = MeshTopology::new(&mesh);
    let mut fm = FastMarching::new(mesh.vertex_count());
    let patch = describe_patch(&mesh, &topo, &mut fm, args.vertex, &params, false)
        // The patch errors name the vertex themselves ("vertex 9 is out of range ..."); a
        // "vertex 9: " in front said it twice.
        .with_context(|| args.input.mesh.display().to_string())?;

    if let Some(path) = &args.distances {
        // The patch's own run left the field of this vertex at this radius in `fm`.
        let field = fm.field();
        crate::out::write_file(path, |out| {
            for (v, p) in mesh.positions.iter().enumerate() {
                let d = field.distance(v as u32);
                if d.is_finite() {
                    writeln!(out, "{} {} {} {}", p.x, p.y, p.z, d)?;
                } else {
                    writeln!(out, "{} {} {} inf", p.x, p.y, p.z)?;
                }
            }
            Ok(())
        })
        .with_context(|| format!("cannot write {}", path.display()))?;
    }

    let d = &patch.descriptor;
    if args.json {
        let circles: Vec<_> = (0..patch.circles.points.len())
            .map(|m| {
                json!({
                    "radius": patch.circles.radii[m],
                    "points": patch.circles.points[m].iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
                    "normals": patch.circles.normals[m].iter().map(|n| [n.x, n.y, n.z]).collect::<Vec<_>>(),
                    "complete": patch.circles.complete[m],
                })
            })
            .collect();
        let value = json!({
            "vertex": d.vertex,
            "position": d.position,
            "normal": d.frame[2],
            "kappa_min": d.kappa_min,
            "kappa_max": d.kappa_max,
            "shape_index": d.shape_index,
            "curvedness": d.curvedness,
            "symmetry_distance": d.symmetry_distance,
            "circles": circles,
            "object_scale": object_scale,
        });
        outln!("{}", serde_json::to_string_pretty(&value)?)?;
    } else {
        outln!("{} vertex {}", args.input.mesh.display(), d.vertex)?;
        outln!(
            "  position   {:.6} {:.6} {:.6} (object scale {object_scale})",
            d.position[0],
            d.position[1],
            d.position[2]
        )?;
        outln!(
            "  normal     {:.4} {:.4} {:.4}",
            d.frame[2][0],
            d.frame[2][1],
            d.frame[2][2]
        )?;
        outln!(
            "  κmin {:.3} 1/m  κmax {:.3} 1/m  shape index {:.3}  curvedness {:.3} 1/m{}",
            d.kappa_min,
            d.kappa_max,
            d.shape_index,
            d.curvedness,
            if d.umbilic { "  (umbilic)" } else { "" }
        )?;
        outln!("  symmetry distance {:.6} m", d.symmetry_distance)?;
        for m in 0..d.circles as usize {
            let nv = d.circle(m);
            let mean = nv.iter().map(|&x| x as f64).sum::<f64>() / nv.len().max(1) as f64;
            outln!(
                "  circle {m}: r = {:.4} m, {} points, mean n·n0 = {mean:.4}{}",
                patch.circles.radii[m],
                nv.len(),
                if d.circle_complete[m] {
                    ""
                } else {
                    "  (incomplete)"
                }
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
