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
    use crate::stability::{grasp_quality, FrictionModel};
    use nalgebra::{Point3, Vector3};

    /// Six contacts at ±x, ±y, ±z of a unit sphere, normals radial: forces in every
    /// direction are resisted through the normals, torques only through friction, so the
    /// true ε is at most μ (a pure torque about z is resisted by at most μ·|p − c|/ρ = μ). Its
    /// independent check: the support of the primitive wrenches in the pure-torque direction
    /// (0, 0, 0, 0, 0, 1), max over wrenches of τ_z, bounds ε from above.
    type Contacts = Vec<(Point3<f64>, Vector3<f64>)>;

    fn six_axis_contacts(mu: f64) -> (Contacts, FrictionModel) {
        let mut contacts = Vec::new();
        for k in 0..3 {
            for s in [1.0, -1.0] {
                let mut n = Vector3::zeros();
                n[k] = s;
                contacts.push((Point3::from(n), n));
            }
        }
        let model = FrictionModel {
            mu,
            edges: 8,
            torque_scale: 1.0,
            centre: Point3::origin(),
        };
        (contacts, model)
    }

    #[test]
    fn epsilon_below_the_floor_is_not_stable_and_an_independent_bound_agrees() {
        let (contacts, model) = six_axis_contacts(2e-4);
        let q = grasp_quality(&contacts, &model).unwrap();
        // Independent upper bound on ε: the wrenches' support in the pure-torque direction.
        let wrenches = crate::stability::primitive_wrenches(&contacts, &model).unwrap();
        let bound = wrenches
            .iter()
            .map(|w| w[5])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(bound <= 2e-4 + 1e-12, "support {bound}");
        assert!(bound < EPSILON_FLOOR);
        // The hull reports a positive ε (the origin is inside), but not above the bound.
        assert!(
            q.epsilon > 0.0 && q.epsilon <= bound + 1e-9,
            "ε {}",
            q.epsilon
        );
        assert!(!is_stable(q.epsilon));
        // The pipeline's verdict is the same rule (ε > 0 here, yet not stable).
        assert!(!q.stable);
    }

    #[test]
    fn the_same_contacts_with_real_friction_are_stable() {
        let (contacts, model) = six_axis_contacts(0.5);
        let q = grasp_quality(&contacts, &model).unwrap();
        assert!(is_stable(q.epsilon), "ε {}", q.epsilon);
    }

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
