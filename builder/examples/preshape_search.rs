//! Re-poses one preshape of a hand so that it does not self-penetrate: searches a grid of the
//! values of the joints named on the command line (5° steps within their limits) for the
//! configuration nearest the preshape (joint-space distance) whose deepest overlap between
//! links that must stay apart is at most 0.1 mm. Prints the best few.
//!
//! `cargo run --release -p graspdb-builder --example preshape_search -- data/hands/sah.toml
//! paper_closed thumb_rot thumb_abd thumb_prox thumb_mid`

use graspdb_builder::collision::{deepest_self_overlap, SelfCollisionPairs};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::hand::self_penetration::root_bodies;
use graspdb_schema::HandModel;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, preshape, joints @ ..] = args.as_slice() else {
        return Err("usage: preshape_search HAND.toml PRESHAPE JOINT...".into());
    };
    let model = HandModel::from_toml_str(&std::fs::read_to_string(path)?, path)?;
    let kin = HandKinematics::resolve(&model)?;
    let pairs = SelfCollisionPairs::new(&model);
    let start = kin.preshape(preshape)?;
    let idx: Vec<usize> = joints
        .iter()
        .map(|j| kin.joint_index(j).ok_or(format!("no joint {j}")))
        .collect::<Result<_, _>>()?;
    let step = 5f64.to_radians();
    let grids: Vec<Vec<f64>> = idx
        .iter()
        .map(|&j| {
            let [lo, hi] = model.joints[j].limits;
            let n = ((hi - lo) / step).floor() as usize;
            (0..=n).map(|k| lo + k as f64 * step).chain([hi]).collect()
        })
        .collect();
    let mut best: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut counter = vec![0usize; idx.len()];
    'outer: loop {
        let mut q = start.clone();
        for (k, &j) in idx.iter().enumerate() {
            q[j] = grids[k][counter[k]];
        }
        kin.apply_couplings(&mut q);
        let d = deepest_self_overlap(&root_bodies(&kin, &q), &pairs, None, 1e-4)
            .map_or(0.0, |o| o.depth);
        if d <= 1e-4 {
            let dist: f64 = idx
                .iter()
                .map(|&j| (q[j] - start[j]).powi(2))
                .sum::<f64>()
                .sqrt();
            best.push((dist, idx.iter().map(|&j| q[j]).collect()));
        }
        for k in 0..idx.len() {
            counter[k] += 1;
            if counter[k] < grids[k].len() {
                continue 'outer;
            }
            counter[k] = 0;
        }
        break;
    }
    best.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (d, v) in best.iter().take(12) {
        let deg: Vec<String> = v.iter().map(|x| format!("{:.1}", x.to_degrees())).collect();
        println!(
            "{:.3} rad from the preshape: {} = {}",
            d,
            joints.join(","),
            deg.join(",")
        );
    }
    Ok(())
}
