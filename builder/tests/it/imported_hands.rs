//! The hands the project ships imported from robot descriptions, as the import tests read
//! them: the description under `../shared/data`, and the overlay and hand file in
//! `data/hands/` that `graspdb hand-import` turns it into.

use graspdb_builder::hand::import::{self, ImportError, ImportOptions, ImportedHand, Overlay};
use std::path::Path;

pub struct ImportedHandCase {
    /// The robot description, relative to `../shared/data`.
    pub description: &'static str,
    /// URDF, else MJCF.
    pub urdf: bool,
    /// The shipped hand file, in `data/hands/`.
    pub hand: &'static str,
    /// Its overlay, in `data/hands/`.
    pub overlay: &'static str,
}

/// Every hand shipped from a robot description.
pub const IMPORTED: [ImportedHandCase; 4] = [
    ImportedHandCase {
        description: "hands/barrett_bh8/urdf/bh282_flat.urdf",
        urdf: true,
        hand: "barrett_bh8_urdf.toml",
        overlay: "barrett_bh8_urdf.overlay.toml",
    },
    ImportedHandCase {
        description: "hands/allegro_menagerie/right_hand.xml",
        urdf: false,
        hand: "allegro.toml",
        overlay: "allegro.overlay.toml",
    },
    ImportedHandCase {
        description: "hands/shadow_hand_menagerie/right_hand.xml",
        urdf: false,
        hand: "shadow.toml",
        overlay: "shadow.overlay.toml",
    },
    ImportedHandCase {
        description: "hands/franka_hand_menagerie/hand.xml",
        urdf: false,
        hand: "franka_hand.toml",
        overlay: "franka_hand.overlay.toml",
    },
];

impl ImportedHandCase {
    /// Its overlay file, parsed.
    pub fn overlay(&self) -> Overlay {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../data/hands")
            .join(self.overlay);
        Overlay::from_toml_str(&std::fs::read_to_string(&path).unwrap(), self.overlay).unwrap()
    }

    /// Imports the description found at `path`, as URDF or MJCF.
    pub fn import(
        &self,
        path: &Path,
        overlay: Option<&Overlay>,
        opts: &ImportOptions,
    ) -> Result<ImportedHand, ImportError> {
        if self.urdf {
            import::import_urdf(path, overlay, opts)
        } else {
            import::import_mjcf(path, overlay, opts)
        }
    }
}
