//! Collision between the hand's superellipsoids and the object (paper §V-A), on parry3d-f64.
//!
//! - [`superellipsoid`]: a hand body as a parry convex shape — a [`parry3d_f64::shape::SupportMap`]
//!   implemented from the superellipsoid's closed-form support function (exact, no sampling,
//!   so no polyhedral approximation error at contacts), plus its inside-outside function F
//!   and the radial Euclidean distance.
//! - [`object`]: the object as a parry `TriMesh` (ORIENTED | MERGE_DUPLICATE_VERTICES, for
//!   inside tests) and its surface discretised at ≤ 2 mm spacing (vertices, edge and face
//!   samples) in a uniform grid, for contacts and penetration depth.
//! - [`penetration`]: depth of a posed body in the object, contacts within a distance.
//! - [`self_collision`]: penetration depth between two hand bodies (GJK/EPA on the support
//!   maps) and the deepest overlap among the link pairs that must stay apart.
//! - [`convert`]: the only place where nalgebra and parry's glam types meet.

pub mod convert;
pub mod object;
pub mod penetration;
pub mod self_collision;
pub mod superellipsoid;

pub use object::ObjectModel;
pub use penetration::{body_contacts, body_penetration, HandBody};
pub use self_collision::{body_pair_depth, deepest_self_overlap, SelfCollisionPairs, SelfOverlap};
pub use superellipsoid::SuperellipsoidShape;

/// An object mesh that cannot be turned into a collision model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollisionError {
    #[error("object mesh: {0}")]
    Mesh(String),
    #[error("surface spacing {0} m is not a finite value > 0")]
    Spacing(f64),
    #[error(transparent)]
    Budget(#[from] crate::budget::BudgetError),
}
