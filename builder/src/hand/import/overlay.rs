//! The overlay: what a robot description does not say about a hand, in a small TOML file.
//! Every key is optional; what is missing is derived (see [`super::import_description`]).
//!
//! ```toml
//! name = "franka_hand"              # the hand's short name (default: the model name)
//! description = "..."
//! palm = "hand"                     # the palm link (default: the base link)
//! palmar = [0.0, 0.0, 1.0]          # the grasping side, in the palm link frame
//! [contact_zone]                    # default: the palm's palmar face centre
//! link = "hand"
//! point = [0.0, 0.0, 0.06]
//! palmar = [0.0, 0.0, 1.0]
//! [[fingers]]                       # default: each chain from the palm to a leaf
//! name = "jaw"
//! joints = ["finger_joint2"]
//! closes = "decreasing"
//! [[couplings]]                     # added to (or replacing) the description's couplings
//! joint = "bh_j21_joint"
//! leader = "bh_j11_joint"
//! multiplier = 1.0
//! [[preshapes]]                     # default: open, half, closed from the finger limits
//! name = "open"
//! joints = { finger_joint2 = 0.04 }
//! [[self_collision.allow]]          # link pairs that may overlap (a knuckle's housing)
//! links = ["rh_thproximal", "rh_thmiddle"]
//! [fit]                             # fitter settings
//! max_bodies = 3
//! ```

use graspdb_schema::hand::{ContactZone, Finger, Preshape, SelfCollision};
use serde::Deserialize;

/// An overlay file. Unknown keys are refused.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Overlay {
    pub name: Option<String>,
    pub description: Option<String>,
    pub palm: Option<String>,
    pub palmar: Option<[f64; 3]>,
    pub contact_zone: Option<ContactZone>,
    #[serde(default)]
    pub fingers: Vec<Finger>,
    #[serde(default)]
    pub couplings: Vec<Coupling>,
    #[serde(default)]
    pub preshapes: Vec<Preshape>,
    /// Link pairs allowed to overlap, copied into the hand file: a description's collision
    /// geometry says nothing about which overlaps are a joint's housing, and without them the
    /// imported hand would fail its self-collision check (issue 14).
    pub self_collision: Option<SelfCollision>,
    pub fit: Option<FitOverlay>,
}

/// `joint = multiplier · leader + offset`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    pub joint: String,
    pub leader: String,
    #[serde(default = "one")]
    pub multiplier: f64,
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

/// Fitter settings an overlay may change.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitOverlay {
    pub max_bodies: Option<usize>,
    pub split_below_iou: Option<f64>,
    pub edge_exponent: Option<f64>,
}

impl Overlay {
    /// Parses overlay TOML; `origin` names the file in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Overlay, super::ImportError> {
        toml::from_str(text).map_err(|e| super::ImportError::Overlay {
            file: origin.to_string(),
            message: e.to_string(),
        })
    }
}
