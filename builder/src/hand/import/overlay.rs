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

use graspdb_schema::hand::{ContactZone, Finger, Mimic, Preshape, SelfCollision};
use serde::de::{Error as _, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::fmt;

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
    /// The file the overlay came from, for errors about what it names (set by
    /// [`Overlay::from_toml_str`]; not a key of the file).
    #[serde(skip)]
    pub origin: String,
}

/// `joint = multiplier · leader + offset`: the [`Mimic`] the importer gives the follower
/// `joint` (the mimic's own `joint` is the leader). Written as a table of `joint`, `leader`,
/// `multiplier` (default 1) and `offset` (default 0), unknown keys refused; read by hand
/// because the table's `leader` is the mimic's `joint`.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupling {
    pub joint: String,
    pub mimic: Mimic,
}

/// The keys of a coupling table.
#[derive(Deserialize)]
#[serde(field_identifier, rename_all = "lowercase")]
enum CouplingKey {
    Joint,
    Leader,
    Multiplier,
    Offset,
}

impl<'de> Deserialize<'de> for Coupling {
    fn deserialize<D: Deserializer<'de>>(de: D) -> Result<Coupling, D::Error> {
        const KEYS: &[&str] = &["joint", "leader", "multiplier", "offset"];
        de.deserialize_struct("Coupling", KEYS, CouplingVisitor)
    }
}

struct CouplingVisitor;

impl<'de> Visitor<'de> for CouplingVisitor {
    type Value = Coupling;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("struct Coupling")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Coupling, A::Error> {
        let (mut joint, mut leader, mut multiplier, mut offset) = (None, None, None, None);
        while let Some(key) = map.next_key()? {
            match key {
                CouplingKey::Joint => joint = Some(map.next_value()?),
                CouplingKey::Leader => leader = Some(map.next_value()?),
                CouplingKey::Multiplier => multiplier = Some(map.next_value()?),
                CouplingKey::Offset => offset = Some(map.next_value()?),
            }
        }
        Ok(Coupling {
            joint: joint.ok_or_else(|| A::Error::missing_field("joint"))?,
            mimic: Mimic {
                joint: leader.ok_or_else(|| A::Error::missing_field("leader"))?,
                multiplier: multiplier.unwrap_or(1.0),
                offset: offset.unwrap_or(0.0),
            },
        })
    }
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
        let mut overlay: Overlay =
            toml::from_str(text).map_err(|e| super::ImportError::Overlay {
                file: origin.to_string(),
                message: graspdb_schema::toml_error::one_line(text, &e),
            })?;
        overlay.origin = origin.to_string();
        Ok(overlay)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn couplings(text: &str) -> Result<Vec<Coupling>, String> {
        Overlay::from_toml_str(text, "o.toml")
            .map(|o| o.couplings)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn a_coupling_table_reads_as_the_followers_mimic() {
        let text = "[[couplings]]\njoint = \"j21\"\nleader = \"j11\"\n\
                    [[couplings]]\njoint = \"j13\"\nleader = \"j12\"\nmultiplier = 0.5\n\
                    offset = -0.25\n";
        let want = |joint: &str, leader: &str, multiplier: f64, offset: f64| Coupling {
            joint: joint.to_string(),
            mimic: Mimic {
                joint: leader.to_string(),
                multiplier,
                offset,
            },
        };
        assert_eq!(
            couplings(text).unwrap(),
            [want("j21", "j11", 1.0, 0.0), want("j13", "j12", 0.5, -0.25)]
        );
    }

    #[test]
    fn a_coupling_table_refuses_missing_unknown_and_mistyped_keys() {
        for (text, says) in [
            (
                "joint = \"a\"\nmultiplier = 2.0\n",
                "missing field `leader`",
            ),
            ("leader = \"a\"\n", "missing field `joint`"),
            (
                "joint = \"a\"\nleader = \"b\"\ngain = 2.0\n",
                "unknown field `gain`, expected one of `joint`, `leader`, `multiplier`, `offset`",
            ),
            (
                "joint = \"a\"\nleader = \"b\"\nmultiplier = \"x\"\n",
                "invalid type: string \"x\", expected f64",
            ),
            ("joint = \"a\"\nleader = 4\n", "line 3"),
        ] {
            let err = couplings(&format!("[[couplings]]\n{text}")).unwrap_err();
            assert!(err.contains(says), "{text:?}: {err}");
        }
        let err = couplings("couplings = [3]\n").unwrap_err();
        assert!(err.contains("expected struct Coupling"), "{err}");
    }
}
