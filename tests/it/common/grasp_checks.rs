//! Checks shared by the tests that verify printed grasps (`plan --json`, `query --json`):
//! the stable grasps of a reply, an object's surface as its file gives it (scaled as the
//! output says), its torque centre and scale computed independently, and ε recomputed
//! through `graspdb quality` from a grasp's printed contacts.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

/// The grasps of a `plan`/`query` JSON reply that say they are stable.
pub fn stable_grasps(reply: &Value) -> Vec<&Value> {
    reply["grasps"]
        .as_array()
        .unwrap_or_else(|| panic!("reply without grasps: {reply}"))
        .iter()
        .filter(|g| g["stable"] == true)
        .collect()
}

/// A mesh file's vertices multiplied by `scale` (about the file's origin, as the build scales)
/// and its triangles.
pub fn scaled_mesh(path: &Path, scale: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mesh = graspdb_builder::mesh::io::load_mesh(path).unwrap().mesh;
    let positions = mesh
        .positions
        .iter()
        .map(|p| [p.x * scale, p.y * scale, p.z * scale])
        .collect();
    (positions, mesh.triangles)
}

/// An object's surface as its mesh file gives it, scaled as a reply says.
pub struct ReplySurface {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Points 0.7 mm apart on it, for the penetration check.
    pub points: Vec<[f64; 3]>,
}

/// The surface of the mesh file `path`, scaled by `reply`'s (a `plan`/`query` JSON)
/// `object_scale`.
pub fn reply_surface(path: &Path, reply: &Value) -> ReplySurface {
    let scale = reply["object_scale"].as_f64().unwrap();
    let (positions, triangles) = scaled_mesh(path, scale);
    let points = super::penetration::surface_points(&positions, &triangles, 0.0007);
    ReplySurface {
        positions,
        triangles,
        points,
    }
}

/// Volume centroid and largest vertex distance from it of a closed, outward mesh (divergence
/// theorem over the tetrahedra to the origin): the pipeline's torque centre and scale,
/// computed here independently.
pub fn centroid_and_radius(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> ([f64; 3], f64) {
    let (mut vol, mut c) = (0.0, [0.0; 3]);
    for t in triangles {
        let [a, b, d] = t.map(|i| positions[i as usize]);
        let v = (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0])
            + a[2] * (b[0] * d[1] - b[1] * d[0]))
            / 6.0;
        vol += v;
        for k in 0..3 {
            c[k] += v * (a[k] + b[k] + d[k]) / 4.0;
        }
    }
    let c = c.map(|x| x / vol);
    let rho = positions
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    (c, rho)
}

/// ε of `grasp`'s contacts through `graspdb quality`, with the torque centre and scale
/// (`centre`, `rho`) given explicitly; the contacts file is written into `dir`.
pub fn quality_epsilon(dir: &Path, grasp: &Value, centre: [f64; 3], rho: f64) -> f64 {
    let f = dir.join(format!("contacts_{}.json", grasp["rank"]));
    std::fs::write(&f, super::penetration::contacts_file_text(grasp)).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_graspdb"))
        .args(["quality", "--json", "--torque-scale"])
        .arg(rho.to_string())
        .arg("--centre")
        .arg(format!("{},{},{}", centre[0], centre[1], centre[2]))
        .arg("--contacts")
        .arg(&f)
        .output()
        .unwrap();
    super::cli::json(&out)["epsilon"].as_f64().unwrap()
}
