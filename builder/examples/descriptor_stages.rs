//! Where the time of the 1000 patch descriptors goes, measured in CPU time so that the figures
//! mean something on a shared, loaded machine.
//!
//! `descriptor_stages [MESH [LONGEST_SIDE_M]] [--repeats N]`
//!
//! Without a mesh it uses the geodesic bench's object: a 30 cm torus with 20 000 vertices.
//! Single-threaded, on this thread's CPU clock (`/proc/thread-self/schedstat`), per 1000
//! samples: the truncated fast marching alone; marching + the M contours; the whole
//! descriptor. Then the rayon batch (`describe_samples_with`): its wall time and the CPU time
//! of all the process's threads (`/proc/self/task/*/schedstat`); CPU / cores is what the batch
//! would take on idle cores. Linux only (it prints "n/a" when the clocks are unreadable).

use std::time::Instant;

use graspdb_builder::descriptor::{
    describe_patch_in, describe_samples_with, DescriptorParams, PatchScratch,
};
use graspdb_builder::geodesic::circles::{contour_levels_into, ContourLevel, ContourScratch};
use graspdb_builder::geodesic::{FastMarching, MeshTopology};
use graspdb_builder::mesh::io::load_mesh;
use graspdb_builder::mesh::sampling::sample_vertices;
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_fixtures::analytic_meshes::torus;

/// CPU nanoseconds from a schedstat file (its first field).
fn schedstat_ns(path: &str) -> Option<u64> {
    std::fs::read_to_string(path)
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn thread_cpu_s() -> Option<f64> {
    schedstat_ns("/proc/thread-self/schedstat").map(|ns| ns as f64 * 1e-9)
}

fn process_cpu_s() -> Option<f64> {
    let mut total = 0u64;
    for entry in std::fs::read_dir("/proc/self/task").ok()? {
        let path = entry.ok()?.path().join("schedstat");
        total += schedstat_ns(path.to_str()?)?;
    }
    Some(total as f64 * 1e-9)
}

fn show(x: Option<f64>) -> String {
    x.map_or("n/a".into(), |s| format!("{:.1} ms", s * 1e3))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut repeats = 3usize;
    if let Some(i) = args.iter().position(|a| a == "--repeats") {
        repeats = args.get(i + 1).ok_or("--repeats needs a value")?.parse()?;
        args.drain(i..=i + 1);
    }
    let (mesh, name) = match args.first() {
        Some(path) => {
            let mut mesh = load_mesh(std::path::Path::new(path))?.mesh;
            let side: f64 = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(0.3);
            scale_to_longest_side(&mut mesh, side);
            (mesh, path.clone())
        }
        None => (
            torus(0.1, 0.05, 200, 100),
            "torus 30 cm, 20k vertices".into(),
        ),
    };
    let topo = MeshTopology::new(&mesh);
    let samples = sample_vertices(&mesh, 1000, 0x5A4D_2011);
    let params = DescriptorParams::default();
    let radii: Vec<f64> = (1..=params.circles)
        .map(|m| params.radius * m as f64 / params.circles as f64)
        .collect();
    println!(
        "{name}: {} vertices, {} samples, R = {} m, M = {}, K = {}",
        mesh.vertex_count(),
        samples.len(),
        params.radius,
        params.circles,
        params.points
    );

    let mut fm = FastMarching::new(mesh.vertex_count());
    let mut levels: Vec<ContourLevel> = Vec::new();
    let mut contour = ContourScratch::default();
    let mut scratch = PatchScratch::default();
    let per_1000 = 1000.0 / samples.len().max(1) as f64 / repeats as f64;
    let stage = |f: &mut dyn FnMut()| -> Option<f64> {
        f(); // warm the buffers
        let t0 = thread_cpu_s()?;
        for _ in 0..repeats {
            f();
        }
        Some((thread_cpu_s()? - t0) * per_1000)
    };
    let mut touched = 0usize;
    let fmm = stage(&mut || {
        for &v in &samples {
            touched += fm.run(&mesh, &topo, v, params.radius).touched().len();
        }
    });
    let contours = stage(&mut || {
        for &v in &samples {
            let field = fm.run(&mesh, &topo, v, params.radius);
            contour_levels_into(&mesh, &topo, &field, &radii, &mut contour, &mut levels);
        }
    });
    let mut failures = 0usize;
    let full = stage(&mut || {
        for &v in &samples {
            if describe_patch_in(&mesh, &topo, &mut fm, &mut scratch, v, &params, false).is_err() {
                failures += 1;
            }
        }
    });
    println!(
        "mean reached vertices per patch: {:.0}",
        touched as f64 / (samples.len() * (repeats + 1)).max(1) as f64
    );
    println!("single thread, CPU time per 1000 patches:");
    println!("  fast marching             {}", show(fmm));
    println!("  + contours                {}", show(contours));
    println!("  whole descriptor          {}", show(full));
    println!(
        "  failed patches            {}",
        failures / (repeats + 1).max(1)
    );

    let cores = rayon::current_num_threads();
    let c0 = process_cpu_s();
    let t0 = Instant::now();
    for _ in 0..repeats {
        std::hint::black_box(describe_samples_with(
            &mesh, &topo, &samples, &params, false,
        ));
    }
    let wall = t0.elapsed().as_secs_f64() * per_1000;
    let cpu = match (c0, process_cpu_s()) {
        (Some(a), Some(b)) => Some((b - a) * per_1000),
        _ => None,
    };
    println!("rayon batch ({cores} threads), per 1000 patches:");
    println!("  wall                      {:.1} ms", wall * 1e3);
    println!("  CPU, all threads          {}", show(cpu));
    println!(
        "  CPU / {cores} (idle-core wall)  {}",
        show(cpu.map(|c| c / cores as f64))
    );
    Ok(())
}
