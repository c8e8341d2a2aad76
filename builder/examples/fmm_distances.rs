//! Geodesic distances from one vertex by our fast marching, for side-by-side comparisons
//! (`bench/potpourri3d_compare.py`).
//!
//! `fmm_distances MESH VERTEX RADIUS [REPEATS] [--longest-side M] [--write-off FILE]` prints
//! one distance per vertex (`inf` beyond RADIUS) on stdout, and on stderr the mean wall time of
//! the topology build, of one truncated run at RADIUS and of one full-mesh run.
//! `--longest-side` scales the mesh first; `--write-off` writes the mesh as loaded (welded,
//! cleaned, scaled) so that another implementation can read exactly the same vertices.

use std::time::Instant;

use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::io::load_mesh;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().collect();
    let mut option = |name: &str| -> Result<Option<String>, Box<dyn std::error::Error>> {
        match args.iter().position(|a| a == name) {
            Some(i) => {
                let value = args
                    .get(i + 1)
                    .cloned()
                    .ok_or(format!("{name} needs a value"))?;
                args.drain(i..=i + 1);
                Ok(Some(value))
            }
            None => Ok(None),
        }
    };
    let longest_side = option("--longest-side")?;
    let write_off = option("--write-off")?;
    if args.len() < 4 {
        return Err("usage: fmm_distances MESH VERTEX RADIUS [REPEATS] [--longest-side M] [--write-off FILE]".into());
    }
    let mut mesh = load_mesh(std::path::Path::new(&args[1]))?.mesh;
    if let Some(m) = longest_side {
        graspdb_builder::mesh::scale::scale_to_longest_side(&mut mesh, m.parse()?);
    }
    if let Some(path) = write_off {
        let mut text = format!("OFF\n{} {} 0\n", mesh.vertex_count(), mesh.triangles.len());
        for p in &mesh.positions {
            text += &format!("{:e} {:e} {:e}\n", p.x, p.y, p.z);
        }
        for t in &mesh.triangles {
            text += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        }
        std::fs::write(&path, text)?;
    }
    let vertex: u32 = args[2].parse()?;
    let radius: f64 = args[3].parse()?;
    let repeats: usize = args.get(4).map(|s| s.parse()).transpose()?.unwrap_or(20);

    let t = Instant::now();
    let topo = MeshTopology::new(&mesh);
    let topology_s = t.elapsed().as_secs_f64();
    let mut fm = FastMarching::new(mesh.vertex_count());
    let time = |fm: &mut FastMarching, r: f64| {
        let t = Instant::now();
        for _ in 0..repeats {
            std::hint::black_box(fm.run(&mesh, &topo, vertex, r).touched().len());
        }
        t.elapsed().as_secs_f64() / repeats as f64
    };
    let full_s = time(&mut fm, f64::MAX);
    let truncated_s = time(&mut fm, radius);
    let field = fm.run(&mesh, &topo, vertex, radius);
    let mut out = String::with_capacity(mesh.vertex_count() * 12);
    for v in 0..mesh.vertex_count() as u32 {
        let d = field.distance(v);
        if d.is_finite() {
            out.push_str(&format!("{d}\n"));
        } else {
            out.push_str("inf\n");
        }
    }
    print!("{out}");
    eprintln!("topology_s {topology_s}");
    eprintln!("fmm_full_s {full_s}");
    eprintln!("fmm_truncated_s {truncated_s}");
    Ok(())
}
