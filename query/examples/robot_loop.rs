//! A robot control loop at 1 kHz asking the query service for grasps every cycle, then printing
//! round-trip latency percentiles.
//!
//! ```text
//! graspdb serve --store DIR &
//! cargo run -p graspdb-query --example robot_loop -- OBJECT [HAND] [SECONDS] [spin|block|hybrid] [SERVICE]
//! ```
//!
//! The request is the benchmark's: k = 10, stable only, the object rotated and shifted, a 100°
//! approach cone about the world −z axis.

use graspdb_client::{ClientOptions, QueryClient, WaitMode};
use graspdb_query::bench::{percentile_us, stats};
use graspdb_schema::ipc::{self, QueryRequest, Status, FLAG_APPROACH_CONE, FLAG_STABLE_ONLY};
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(object) = args.first() else {
        eprintln!("usage: robot_loop OBJECT [HAND] [SECONDS] [spin|block|hybrid] [SERVICE]");
        std::process::exit(2);
    };
    let hand = args.get(1).map(String::as_str).unwrap_or("");
    let seconds: f64 = args.get(2).map_or(Ok(5.0), |s| s.parse())?;
    let wait: WaitMode = args.get(3).map_or(Ok(WaitMode::Hybrid), |s| s.parse())?;
    let service = args
        .get(4)
        .map(String::as_str)
        .unwrap_or(graspdb_client::service::DEFAULT_SERVICE);

    let mut req = QueryRequest::new(0, object, 10).ok_or("object name too long")?;
    req.hand = ipc::write_name(hand).ok_or("hand name too long")?;
    req.flags = FLAG_STABLE_ONLY | FLAG_APPROACH_CONE;
    req.min_epsilon = 0.0;
    req.object_translation = [0.4, -0.1, 0.8];
    let half = 15f32.to_radians();
    req.object_rotation = [0.0, 0.0, half.sin(), half.cos()];
    req.approach_axis = [0.0, 0.0, -1.0];
    req.approach_max_angle = 100f32.to_radians();

    let mut client = QueryClient::connect_with(
        service,
        ClientOptions {
            wait,
            ..ClientOptions::default()
        },
    )?;
    let period = Duration::from_millis(1);
    let cycles = (seconds * 1000.0) as u64;
    let mut samples = Vec::with_capacity(cycles as usize);
    let (mut failures, mut missed) = (0u64, 0u64);
    let start = Instant::now();
    let mut next = start + period;
    for i in 0..cycles {
        req.request_id = i;
        let t0 = Instant::now();
        match client.query(&req) {
            Ok(reply) if reply.status() == Some(Status::Ok) => {
                std::hint::black_box(reply.grasps().first().map(|g| g.translation));
                samples.push(t0.elapsed().as_nanos() as u64);
            }
            Ok(reply) => {
                eprintln!("cycle {i}: status {:?}", reply.status());
                failures += 1;
            }
            Err(e) => {
                eprintln!("cycle {i}: {e}");
                failures += 1;
            }
        }
        // The rest of the cycle: the "controller" sleeps until the next 1 ms tick.
        let now = Instant::now();
        if now < next {
            std::thread::sleep(next - now);
        } else {
            missed += 1;
        }
        next += period;
    }
    let s = stats(samples.clone(), 1, start.elapsed());
    samples.sort_unstable();
    println!(
        "{} cycles at 1 kHz ({wait}): p50 {:.2} µs, p90 {:.2} µs, p99 {:.2} µs, p99.9 {:.2} µs, max {:.1} µs; {failures} failed, {missed} late cycles",
        s.samples,
        s.p50_us,
        percentile_us(&samples, 90.0),
        s.p99_us,
        s.p999_us,
        s.max_us
    );
    Ok(())
}
