//! The one text layout of grasp tables (`query`, `plan`): rank (the index's order), preshape,
//! stable, ε, Ds, contacts, then the pose (object ← hand root, or world ← hand root with
//! `--object-pose`): translation (m) and rotation quaternion `[qx, qy, qz, qw]`.

use crate::out::outln;
use graspdb_app::json::GraspsJson;

/// Prints the heading line, the zero-grasp reasons when there is no grasp (or no stable one),
/// and the table.
pub fn print_grasps(out: &GraspsJson, reasons: &[String]) -> std::io::Result<()> {
    outln!(
        "{} (scale {}) with {}: {} grasps",
        out.object,
        out.object_scale,
        out.hand,
        out.grasps.len()
    )?;
    if out.grasps.is_empty() || !out.grasps.iter().any(|g| g.stable) {
        // Say why, from the stored (or just computed) reasons, not just an empty table.
        match reasons.first() {
            Some(_) => {
                for r in reasons {
                    outln!("{r}")?;
                }
            }
            None if out.grasps.is_empty() => outln!("no grasp")?,
            None => outln!("no stable grasp")?,
        }
    }
    if out.grasps.is_empty() {
        return Ok(());
    }
    outln!(
        "{:<5} {:<15} {:<7} {:<11} {:<11} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "rank",
        "preshape",
        "stable",
        "epsilon",
        "Ds",
        "contacts",
        "x",
        "y",
        "z",
        "qx",
        "qy",
        "qz",
        "qw"
    )?;
    for g in &out.grasps {
        let [x, y, z] = g.pose.translation;
        let [qx, qy, qz, qw] = g.pose.rotation;
        outln!(
            "{:<5} {:<15} {:<7} {:<11.6} {:<11.5} {:>8} {x:>8.4} {y:>8.4} {z:>8.4} {qx:>8.4} {qy:>8.4} {qz:>8.4} {qw:>8.4}",
            g.rank,
            g.preshape,
            g.stable,
            g.epsilon,
            g.dissimilarity,
            g.contacts.len()
        )?;
    }
    Ok(())
}
