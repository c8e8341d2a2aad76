//! Self-collision of every preshape of a hand file: every pair of links that must stay apart
//! whose bodies overlap, with the penetration depth (GJK/EPA).
//!
//! `cargo run -p graspdb-builder --example self_collision_report -- data/hands/sah.toml`

use graspdb_builder::collision::{body_pair_depth, SelfCollisionPairs};
use graspdb_builder::hand::kinematics::HandKinematics;
use graspdb_builder::hand::self_penetration::{root_bodies, SELF_PENETRATION_LIMIT};
use graspdb_schema::HandModel;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: self_collision_report HAND.toml")?;
    let model = HandModel::from_toml_str(&std::fs::read_to_string(&path)?, &path)?;
    let kin = HandKinematics::resolve(&model)?;
    let pairs = SelfCollisionPairs::new(&model);
    for p in &model.preshapes {
        let q = kin.preshape(&p.name)?;
        let bodies = root_bodies(&kin, &q);
        let mut found = Vec::new();
        for (i, a) in bodies.iter().enumerate() {
            for b in &bodies[i + 1..] {
                if !pairs.checked(a.link, b.link) {
                    continue;
                }
                let d = body_pair_depth(a, b);
                if d > 0.0 {
                    found.push((d, a.link, b.link));
                }
            }
        }
        found.sort_by(|x, y| y.0.total_cmp(&x.0));
        let bad = found
            .iter()
            .filter(|f| f.0 > SELF_PENETRATION_LIMIT)
            .count();
        println!("{} {}: {bad} pairs deeper than 0.5 mm", model.name, p.name);
        for (d, a, b) in found {
            println!(
                "  {:>7.2} mm  {} / {}",
                d * 1e3,
                model.links[a as usize].name,
                model.links[b as usize].name
            );
        }
    }
    Ok(())
}
