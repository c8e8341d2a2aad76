//! Geodesic distances from one vertex by our fast marching, for side-by-side comparisons
//! (`bench/potpourri3d_compare.py`).
//!
//! `fmm_distances MESH VERTEX RADIUS [REPEATS]` prints one distance per vertex (`inf` beyond
//! RADIUS) on stdout, and on stderr the mean wall time of the topology build, of one truncated
//! run at RADIUS and of one full-mesh run.

use std::time::Instant;

use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::io::load_mesh;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        return Err("usage: fmm_distances MESH VERTEX RADIUS [REPEATS]".into());
    }
    let mesh = load_mesh(std::path::Path::new(&args[1]))?.mesh;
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
