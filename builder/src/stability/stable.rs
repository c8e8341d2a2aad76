//! When a grasp counts as stable: Ferrari–Canny ε above [`EPSILON_FLOOR`], a floor that the
//! hull's round-off cannot cross (design.md: ε = 1e-4 is not force closure).
//!
//! Derivation (details and the measurements in docs/design/stability.md, "The ε floor"):
//!
//! - Wrench scale. Every primitive wrench is w = (f, (p − c) × f / ρ) with f = −n + μ·t, so
//!   |f| = √(1 + μ²), and |p − c| ≤ ρ (contacts are object surface points, ρ the object's
//!   largest vertex distance from c): every coordinate is at most W = √(1 + μ²) in size
//!   (1.118 at μ = 0.5) and the wrenches' spread at most 2W.
//! - Qhull's precision. The hull is built with `QJ`: qhull moves every coordinate by a random
//!   amount in [−J, J], so each hull facet moves by at most √6·J and the ε it reports differs
//!   from the true one by at most √6·J. J starts at 30000·DISTround, DISTround =
//!   ε_mach·(6·Σ|x|·1.01 + max|x|) ≤ 2.2e-16·(6·6W·1.01 + W) ≈ 9.3e-15 at μ = 0.5, so
//!   J₀ ≈ 2.8e-10; after two failed attempts qhull multiplies J by 10 per attempt, up to
//!   1e-2 of the spread. The floor is √6·J₀·10⁶ ≈ 6.9e-4, rounded up to 1e-3: a hull that
//!   qhull built within six joggle increases (near-flat wrench sets need a few) cannot report
//!   an ε above the floor for contacts whose true ε is 0.
//! - What it means: in the normalised wrench space a grasp with ε = 1e-3 resists, in its
//!   weakest direction, a disturbance of 0.1 % of the total normal grip force (for torques,
//!   0.1 % of the grip force times ρ). That is far below the 8-edge cone's own linearisation
//!   error (the octagon loses μ·(1 − cos 22.5°) ≈ 3.8 % of the cone), so a grasp under the floor
//!   is not force closure in any sense a real hand could use.

/// The floor and the rule live in the schema, so the query side (which has no geometry)
/// ranks and filters by the same definition; the derivation above is why the value is 1e-3.
pub use graspdb_schema::grasp::{is_stable, EPSILON_FLOOR};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_is_above_the_joggle_bound_of_six_increases() {
        let w = (1.0f64 + 0.25).sqrt();
        let distround = f64::EPSILON * (6.0 * 6.0 * w * 1.01 + w);
        let j0 = 30000.0 * distround;
        let bound = 6f64.sqrt() * j0 * 1e6;
        assert!(
            bound < EPSILON_FLOOR && bound > 0.5 * EPSILON_FLOOR,
            "{bound}"
        );
    }
}
