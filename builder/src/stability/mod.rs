//! Contacts and grasp stability (paper §V-B): primitive wrenches of linearised Coulomb friction
//! cones ([`wrench`]), the Ferrari–Canny ε quality ([`ferrari_canny`]) and the clustered hand–
//! object contacts that feed them ([`contacts`]); a grasp is stable when ε is above the
//! documented floor ([`stable`]).

pub mod contacts;
pub mod ferrari_canny;
pub mod stable;
pub mod wrench;

pub use ferrari_canny::{
    epsilon_l1, epsilon_l1_full_hull, epsilon_linf, grasp_quality, grasp_quality_within,
    hull_bytes, GraspQuality, QualityMetric, LINF_MAX_POINTS,
};
pub use stable::{is_stable, EPSILON_FLOOR};
pub use wrench::{primitive_wrenches, FrictionModel, Wrench};

/// Why a quality could not be computed. Each variant names the contact or parameter at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StabilityError {
    #[error("contact {index}: {reason}")]
    InvalidContact { index: usize, reason: String },
    #[error("friction model: {field}: {reason}")]
    InvalidModel { field: &'static str, reason: String },
    #[error("convex hull of the primitive wrenches failed (qhull): {0}")]
    Hull(String),
    #[error(transparent)]
    Budget(#[from] crate::budget::BudgetError),
}
