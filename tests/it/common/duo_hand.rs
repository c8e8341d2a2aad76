//! A two-link test hand ("duo": a palm and one finger, one body each, one revolute joint) for
//! the CLI and service tests that write small stores through the store API.

use graspdb_schema::hand::{ContactZone, HandModel, Joint, Link, Superellipsoid};
use graspdb_schema::Pose;

/// The duo hand with the given preshapes (all joints at 0).
pub fn duo_hand(preshapes: &[&str]) -> HandModel {
    let body = Superellipsoid {
        semi_axes: [0.01, 0.01, 0.02],
        exponents: [1.0, 1.0],
        pose: Pose::IDENTITY,
    };
    HandModel {
        name: "duo".into(),
        description: String::new(),
        root: "palm".into(),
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
            kind: graspdb_schema::JointType::Revolute,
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
        fingers: vec![],
        preshapes: super::test_records::preshapes(preshapes),
        contact_zone: ContactZone {
            link: "finger".into(),
            point: [0.0; 3],
            palmar: [0.0, 0.0, -1.0],
        },
        self_collision: Default::default(),
    }
}
