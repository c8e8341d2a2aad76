//! Primitive contact wrenches of a linearised Coulomb friction cone (paper §V-B; Ferrari and
//! Canny 1992).
//!
//! A contact at point p with the object's outward unit normal n pushes along the inward normal
//! −n with a unit normal component. Its friction cone of half-angle atan μ is approximated by
//! `edges` forces f_k = −n + μ(cos θ_k t₁ + sin θ_k t₂), θ_k = 2πk/edges, each giving the
//! wrench w_k = (f_k, (p − c) × f_k / ρ), with c the torque centre and ρ the torque scale (the
//! object's largest distance from its centroid in the pipeline, as GraspIt does), so forces
//! and torques are commensurate.

use super::StabilityError;
use nalgebra::{Point3, Vector3};

/// A 6-D wrench `[fx, fy, fz, τx/ρ, τy/ρ, τz/ρ]`.
pub type Wrench = [f64; 6];

/// The friction cone and torque normalisation used to turn contacts into wrenches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionModel {
    /// Coulomb friction coefficient μ ≥ 0.
    pub mu: f64,
    /// Edges of the linearised cone (≥ 3 when μ > 0; ignored when μ = 0, where each contact
    /// gives its normal force alone).
    pub edges: u32,
    /// ρ > 0: torques are divided by it (m).
    pub torque_scale: f64,
    /// c: the point torques are taken about (object frame).
    pub centre: Point3<f64>,
}

impl FrictionModel {
    fn validate(&self) -> Result<(), StabilityError> {
        if !(self.mu.is_finite() && self.mu >= 0.0) {
            return Err(StabilityError::InvalidModel {
                field: "mu",
                reason: format!("{} is not a finite value ≥ 0", self.mu),
            });
        }
        if self.mu > 0.0 && self.edges < 3 {
            return Err(StabilityError::InvalidModel {
                field: "edges",
                reason: format!(
                    "{} edges cannot span a friction cone (need ≥ 3)",
                    self.edges
                ),
            });
        }
        if self.edges > 1024 {
            return Err(StabilityError::InvalidModel {
                field: "edges",
                reason: format!("{} edges is more than the supported 1024", self.edges),
            });
        }
        if !(self.torque_scale.is_finite() && self.torque_scale > 0.0) {
            return Err(StabilityError::InvalidModel {
                field: "torque_scale",
                reason: format!("{} is not a finite value > 0", self.torque_scale),
            });
        }
        if !self.centre.iter().all(|v| v.is_finite()) {
            return Err(StabilityError::InvalidModel {
                field: "centre",
                reason: "not finite".into(),
            });
        }
        Ok(())
    }
}

/// Two unit tangents (t₁, t₂) with t₁ × t₂ = n, chosen deterministically from n.
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    // Cross with the world axis least aligned with n: never near-parallel, so well conditioned.
    let a = n.abs();
    let helper = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let t1 = helper.cross(n).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// The primitive wrenches of every contact `(point, outward normal)`, `edges` per contact
/// (one when μ = 0). Normals need not be unit; zero or non-finite input is an error naming the
/// contact.
pub fn primitive_wrenches(
    contacts: &[(Point3<f64>, Vector3<f64>)],
    model: &FrictionModel,
) -> Result<Vec<Wrench>, StabilityError> {
    model.validate()?;
    let per_contact = if model.mu > 0.0 {
        model.edges as usize
    } else {
        1
    };
    let mut out = Vec::with_capacity(contacts.len() * per_contact);
    for (index, (p, n)) in contacts.iter().enumerate() {
        if !p.iter().chain(n.iter()).all(|v| v.is_finite()) {
            return Err(StabilityError::InvalidContact {
                index,
                reason: "point or normal is not finite".into(),
            });
        }
        let len = n.norm();
        if len < 1e-12 {
            return Err(StabilityError::InvalidContact {
                index,
                reason: "normal has zero length".into(),
            });
        }
        let inward = -n / len;
        let (t1, t2) = tangent_basis(&inward);
        let arm = (p - model.centre) / model.torque_scale;
        for k in 0..per_contact {
            let f = if per_contact == 1 {
                inward
            } else {
                let th = std::f64::consts::TAU * k as f64 / per_contact as f64;
                inward + model.mu * (th.cos() * t1 + th.sin() * t2)
            };
            let t = arm.cross(&f);
            out.push([f.x, f.y, f.z, t.x, t.y, t.z]);
        }
    }
    Ok(out)
}
