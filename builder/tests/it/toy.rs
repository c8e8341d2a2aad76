//! What the adjustment tests' toy hands share: a box to close onto, the model of a hand whose
//! bodies the test poses itself (its geometry solved by hand), and its joints about −z.

use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::hand::{ContactZone, Finger, HandModel, Joint, Link, SelfCollision};
use graspdb_schema::{JointType, Pose};
use nalgebra::Point3;

/// The closed box [lo, hi], outward, 12 triangles.
pub fn slab(lo: [f64; 3], hi: [f64; 3]) -> SurfaceMesh {
    let c = |i: usize| {
        Point3::new(
            if i & 1 == 0 { lo[0] } else { hi[0] },
            if i & 2 == 0 { lo[1] } else { hi[1] },
            if i & 4 == 0 { lo[2] } else { hi[2] },
        )
    };
    let triangles = vec![
        [0, 2, 3],
        [0, 3, 1], // z = lo
        [4, 5, 7],
        [4, 7, 6], // z = hi
        [0, 1, 5],
        [0, 5, 4], // y = lo
        [2, 6, 7],
        [2, 7, 3], // y = hi
        [0, 4, 6],
        [0, 6, 2], // x = lo
        [1, 3, 7],
        [1, 7, 5], // x = hi
    ];
    let m = SurfaceMesh::new((0..8).map(c).collect(), triangles);
    assert!(m.signed_volume() > 0.0);
    m
}

/// A joint about −z (closing, q > 0, swings a finger in the xy plane from +x towards −y),
/// `x` along +x from its parent.
pub fn joint(name: &str, kind: JointType, parent: &str, child: &str, x: f64) -> Joint {
    Joint {
        name: name.into(),
        kind,
        parent: parent.into(),
        child: child.into(),
        origin: Pose {
            translation: [x, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        },
        axis: [0.0, 0.0, -1.0],
        limits: if kind == JointType::Fixed {
            [0.0, 0.0]
        } else {
            [0.0, 1.5]
        },
        mimic: None,
    }
}

/// The model of a toy hand: bodiless links (the test's `root_bodies` poses the bodies), root
/// `palm` (the first link), one finger `f` of `finger` joints, the contact zone on the palm
/// facing −y, no preshapes.
pub fn model(
    name: &str,
    links: &[&str],
    joints: Vec<Joint>,
    finger: &[&str],
    self_collision: SelfCollision,
) -> HandModel {
    HandModel {
        name: name.into(),
        description: String::new(),
        root: links[0].into(),
        links: links
            .iter()
            .map(|n| Link {
                name: (*n).into(),
                bodies: vec![],
            })
            .collect(),
        joints,
        fingers: vec![Finger {
            name: "f".into(),
            joints: finger.iter().map(|j| (*j).into()).collect(),
            closes: Default::default(),
        }],
        preshapes: vec![],
        contact_zone: ContactZone {
            link: "palm".into(),
            point: [0.0; 3],
            palmar: [0.0, -1.0, 0.0],
        },
        self_collision,
    }
}
