//! Surface matching (paper §IV-B to §IV-D): the hand patch of a preshape is compared with every
//! sampled object patch, and the best matches become hand placements.
//!
//! Order, as in the paper: the QSD filter ([`shape_index_filter`], |Si_o − Si_h| ≤ ΔS), then the
//! symmetry filter ([`symmetry_filter`], the most symmetric fraction of the survivors), then the
//! dissimilarity Ds ([`dissimilarity`], eq. 5) ranks what is left, and [`placement`] turns each
//! survivor into an object ← hand-root pose. [`ranking::match_object`] runs the whole chain;
//! [`hand_patch`] computes the hand side once per preshape.

pub mod antipodal;
pub mod dissimilarity;
pub mod hand_patch;
pub mod placement;
pub mod ranking;
pub mod shape_index_filter;
pub mod symmetry_filter;

pub use dissimilarity::{DissimilarityError, HandCircles};
pub use placement::{place_hand, Roll, RollSource};
pub use ranking::{match_object, MatchOutcome};

/// Errors of the matching stage. Each names the descriptor or parameter at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MatchError {
    /// A matching parameter is out of range.
    #[error("matching parameter {field} = {value}: {reason}")]
    Parameter {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// The hand patch descriptor cannot be used.
    #[error("hand patch descriptor: {0}")]
    HandPatch(DissimilarityError),
    /// The hand patch's frame or centre is degenerate.
    #[error("hand patch descriptor: frame or centre is degenerate or not finite")]
    HandFrame,
    /// An object descriptor was computed with a different M or K than the hand patch.
    #[error(
        "object descriptor {sample}: {circles} circles × {points} points \
         (normal_variation of {values}), the hand patch has {hand_circles} × {hand_points}"
    )]
    Layout {
        sample: usize,
        circles: u16,
        points: u16,
        values: usize,
        hand_circles: usize,
        hand_points: usize,
    },
}
