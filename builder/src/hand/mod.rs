//! The hand (paper §III-A): a multi-body hand modelled with superellipsoids, its forward
//! kinematics, and the single closed, manifold hand mesh of a configuration.
//!
//! Pipeline: [`kinematics::HandKinematics`] poses every body for a joint vector →
//! [`signed_distance::signed_distance_grid`] samples min-over-bodies of the signed radial
//! distance on a regular grid → [`marching::marching_tetrahedra`] extracts the zero level set →
//! [`hand_mesh::hand_mesh`] keeps the largest component and finds the contact-zone centre
//! ([`contact_zone`]).
//!
//! Frames: everything is in the hand root frame ("root ← link"), SI units.

pub mod contact_zone;
pub mod fitting;
pub mod hand_mesh;
pub mod import;
pub mod kinematics;
pub mod marching;
pub mod self_penetration;
pub mod signed_distance;
pub mod superellipsoid;

pub use hand_mesh::{check_hand_mesh, hand_mesh, hand_mesh_within, HandMesh};
pub use kinematics::{HandKinematics, PosedBody};
pub use signed_distance::DEFAULT_SPACING;

use graspdb_schema::HandModelError;

/// Why a hand mesh or configuration could not be produced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandError {
    /// The hand file itself is unusable.
    #[error(transparent)]
    Model(#[from] HandModelError),
    /// A preshape name that the hand does not define.
    #[error("hand \"{hand}\" has no preshape \"{name}\"; available: {available}")]
    UnknownPreshape {
        hand: String,
        name: String,
        available: String,
    },
    /// A joint vector of the wrong length.
    #[error("joint vector has {got} values, hand \"{hand}\" has {expected} joints")]
    JointCount {
        hand: String,
        expected: usize,
        got: usize,
    },
    /// A grid spacing that is not a positive, finite length.
    #[error("grid spacing {0} m: must be finite and at least 1e-4 m")]
    BadSpacing(f64),
    /// The grid would need more points than [`signed_distance::MAX_GRID_POINTS`].
    #[error("grid of {points} points at spacing {spacing} m exceeds the limit of {limit}")]
    GridTooLarge {
        points: usize,
        spacing: f64,
        limit: usize,
    },
    /// The bodies span so far along one axis that the grid's size cannot even be counted.
    #[error(
        "the hand's bodies span {extent:.3e} m along one axis: a grid at spacing {spacing} m would exceed the limit of {limit} points (semi-axes are in metres)"
    )]
    HandTooLarge {
        extent: f64,
        spacing: f64,
        limit: usize,
    },
    /// The hand has no bodies, or the zero level set is empty.
    #[error(
        "the hand has no surface at spacing {spacing} m (no bodies, or bodies below one grid cell)"
    )]
    EmptyMesh { spacing: f64 },
    /// The grid or mesh would exceed the memory budget (checked before allocating).
    #[error(transparent)]
    Budget(#[from] crate::budget::BudgetError),
    /// No hand-mesh vertex faces the palmar direction of the contact-zone anchor.
    #[error("no hand-mesh vertex faces the palmar direction of contact_zone (link \"{link}\")")]
    NoPalmarVertex { link: String },
}
