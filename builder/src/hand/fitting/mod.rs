//! Superellipsoids for a link's collision geometry: the step that turns a robot description
//! (URDF, MJCF, CAD link meshes) into the hand model of paper §III-A.
//!
//! [`fit_link`] takes a [`LinkGeometry`] (primitives and triangle meshes posed in the link
//! frame) and returns the bodies, in the link frame, with a [`FitReport`]:
//! - primitives map in closed form ([`primitive_fit`]): sphere exactly, box and cylinder with
//!   small exponents, capsule by its best ε1;
//! - meshes are fitted by least squares on the inside-outside function
//!   ([`superellipsoid_fit`], Solina and Bajcsy; Jaklič, Leonardis and Solina), from the
//!   principal axes; a mesh that one body fits poorly gets more, up to
//!   [`FitOptions::max_bodies`]: equal slabs along the principal axis ([`split`]) or the cells
//!   of a k-means partition of its inside, refined jointly against its volume (`refine`);
//! - the report gives the volume IoU against the collision geometry and the largest surface
//!   distance ([`fit_report`]).
//!
//! Deterministic for a given [`FitOptions::seed`].

pub mod fit_report;
pub mod link_geometry;
mod mesh_fit;
pub mod mesh_inside;
pub mod primitive_fit;
mod refine;
pub mod split;
pub mod superellipsoid_fit;

pub use fit_report::FitReport;
pub use link_geometry::{CollisionPart, CollisionShape, LinkGeometry};
pub use superellipsoid_fit::LsqOptions;

use graspdb_schema::hand::Superellipsoid;
use graspdb_schema::Pose;
use link_geometry::{PreparedLink, SplitMix};

/// Settings of [`fit_link`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Most superellipsoids for one mesh part (the split limit).
    pub max_bodies: usize,
    /// A mesh whose fit has a lower (selection) IoU than this gets more bodies, and candidates
    /// below it are refined against the volume.
    pub split_below_iou: f64,
    /// Levenberg–Marquardt steps of the joint volume refinement (0: none).
    pub refine_iterations: usize,
    /// Surface points per least-squares fit.
    pub fit_points: usize,
    /// Uniform points used to choose among fits of a mesh.
    pub selection_samples: usize,
    /// Uniform points for the reported volume IoU.
    pub iou_samples: usize,
    /// Surface points for the reported largest surface distance.
    pub surface_samples: usize,
    /// ε1 = ε2 for boxes and ε1 for cylinders.
    pub edge_exponent: f64,
    pub seed: u64,
    pub lsq: LsqOptions,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            max_bodies: 5,
            split_below_iou: 0.88,
            refine_iterations: 25,
            fit_points: 300,
            selection_samples: 8000,
            iou_samples: 20_000,
            surface_samples: 2000,
            edge_exponent: 0.2,
            seed: 1,
            lsq: LsqOptions::default(),
        }
    }
}

/// Geometry that cannot be fitted. Each variant names the part at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("the link has no collision geometry")]
    Empty,
    #[error("collision part {part}: {reason}")]
    BadPart { part: usize, reason: String },
}

/// Superellipsoids (posed in the link frame) for a link's collision geometry, and the fit's
/// report. One body per primitive; one to `max_bodies` per mesh.
pub fn fit_link(
    geometry: &LinkGeometry,
    opts: &FitOptions,
) -> Result<(Vec<Superellipsoid>, FitReport), FitError> {
    if geometry.parts.is_empty() {
        return Err(FitError::Empty);
    }
    for (k, part) in geometry.parts.iter().enumerate() {
        check_part(k, &part.shape)?;
    }
    let link = PreparedLink::new(geometry);
    let mut rng = SplitMix::new(opts.seed);
    let mut bodies = Vec::new();
    let mut methods = Vec::new();
    for (k, (part, prepared)) in geometry.parts.iter().zip(&link.parts).enumerate() {
        let local = match &part.shape {
            CollisionShape::Sphere { radius } => Some(("sphere", primitive_fit::sphere(*radius))),
            CollisionShape::Cuboid { half_extents } => Some((
                "box",
                primitive_fit::cuboid(*half_extents, opts.edge_exponent),
            )),
            CollisionShape::Cylinder {
                radius,
                half_length,
            } => Some((
                "cylinder",
                primitive_fit::cylinder(*radius, *half_length, opts.edge_exponent),
            )),
            CollisionShape::Capsule {
                radius,
                half_length,
            } => Some(("capsule", primitive_fit::capsule(*radius, *half_length))),
            CollisionShape::Mesh { .. } => None,
        };
        match local {
            Some((method, mut body)) => {
                let local = body.pose.to_isometry().ok_or_else(|| FitError::BadPart {
                    part: k,
                    reason: format!("fitted pose {:?} is not a valid pose", body.pose),
                })?;
                body.pose = Pose::from_isometry(&(part.pose * local));
                bodies.push(body);
                methods.push(method.to_string());
            }
            None => {
                let fit =
                    mesh_fit::fit_mesh_part(prepared, opts, &mut rng).ok_or(FitError::BadPart {
                        part: k,
                        reason: "the mesh has no area".into(),
                    })?;
                methods.push(fit.method);
                bodies.extend(fit.bodies);
            }
        }
    }
    let report = FitReport::measure(&link, &bodies, methods, opts, &mut rng);
    Ok((bodies, report))
}

fn check_part(part: usize, shape: &CollisionShape) -> Result<(), FitError> {
    let bad = |reason: String| Err(FitError::BadPart { part, reason });
    let positive = |what: &str, v: f64| -> Result<(), FitError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            bad(format!("{what} {v} must be a positive length"))
        }
    };
    match shape {
        CollisionShape::Sphere { radius } => positive("radius", *radius),
        CollisionShape::Cuboid { half_extents } => half_extents
            .iter()
            .try_for_each(|&h| positive("box half-extent", h)),
        CollisionShape::Cylinder {
            radius,
            half_length,
        } => positive("radius", *radius).and(positive("half-length", *half_length)),
        CollisionShape::Capsule {
            radius,
            half_length,
        } => {
            positive("radius", *radius)?;
            if half_length.is_finite() && *half_length >= 0.0 {
                Ok(())
            } else {
                bad(format!("half-length {half_length} must be ≥ 0"))
            }
        }
        CollisionShape::Mesh {
            positions,
            triangles,
        } => {
            if triangles.is_empty() {
                return bad("the mesh has no triangles".into());
            }
            if let Some(v) = positions
                .iter()
                .position(|p| !p.coords.iter().all(|c| c.is_finite()))
            {
                return bad(format!("mesh vertex {v} is not finite"));
            }
            if let Some(t) = triangles
                .iter()
                .position(|t| t.iter().any(|&i| i as usize >= positions.len()))
            {
                return bad(format!("mesh triangle {t} names a missing vertex"));
            }
            Ok(())
        }
    }
}
