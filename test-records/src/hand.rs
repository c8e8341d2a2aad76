//! Hands: a one-link palm and a two-link "duo".

use graspdb_schema::hand::{
    ContactZone, HandModel, Joint, JointType, Link, Preshape, Superellipsoid,
};
use graspdb_schema::Pose;
use std::collections::BTreeMap;

/// Preshapes named `names`, each leaving every joint at 0.
pub fn preshapes(names: &[&str]) -> Vec<Preshape> {
    names
        .iter()
        .map(|n| Preshape {
            name: (*n).into(),
            description: String::new(),
            joints: BTreeMap::new(),
        })
        .collect()
}

/// A one-link hand `name`: a bodiless `palm`, no joints, the given preshapes, and its contact
/// zone at the palm's origin facing +z.
pub fn palm_hand(name: &str, preshape_names: &[&str]) -> HandModel {
    HandModel {
        name: name.into(),
        description: String::new(),
        root: "palm".into(),
        links: vec![Link {
            name: "palm".into(),
            bodies: vec![],
        }],
        joints: vec![],
        fingers: vec![],
        preshapes: preshapes(preshape_names),
        contact_zone: ContactZone {
            link: "palm".into(),
            point: [0.0; 3],
            palmar: [0.0, 0.0, 1.0],
        },
        self_collision: Default::default(),
    }
}

/// The two-link hand "duo": a palm and one finger, one 1 × 1 × 2 cm ellipsoid each, the finger
/// on a revolute joint `j0` 5 cm above the palm about y (±1.6 rad), the given preshapes (all
/// joints at 0), and its contact zone on the finger facing −z.
pub fn duo_hand(preshape_names: &[&str]) -> HandModel {
    let body = Superellipsoid {
        semi_axes: [0.01, 0.01, 0.02],
        exponents: [1.0, 1.0],
        pose: Pose::IDENTITY,
    };
    HandModel {
        name: "duo".into(),
        links: vec![
            Link {
                name: "palm".into(),
                bodies: vec![body.clone()],
            },
            Link {
                name: "finger".into(),
                bodies: vec![body],
            },
        ],
        joints: vec![Joint {
            name: "j0".into(),
            kind: JointType::Revolute,
            parent: "palm".into(),
            child: "finger".into(),
            origin: Pose {
                translation: [0.0, 0.0, 0.05],
                rotation: [0.0, 0.0, 0.0, 1.0],
            },
            axis: [0.0, 1.0, 0.0],
            limits: [-1.6, 1.6],
            mimic: None,
        }],
        contact_zone: ContactZone {
            link: "finger".into(),
            point: [0.0; 3],
            palmar: [0.0, 0.0, -1.0],
        },
        ..palm_hand("duo", preshape_names)
    }
}
