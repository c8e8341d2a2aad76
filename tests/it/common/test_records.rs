//! Defaults for the records the CLI and service tests write through the store API, so each
//! test states only the fields it is about (`ObjectRecord { object_scale: 0.5,
//! ..object_record("cube") }`): objects, hands, grasps and build metadata.

use graspdb_schema::hand::{ContactZone, HandModel, Link, Preshape};
use graspdb_schema::{BuildMetadata, BuildParameters, Grasp, ObjectRecord, Pose, SCHEMA_VERSION};
use std::collections::BTreeMap;

/// An object record named `name` (file `NAME.obj`), scale 1, friction 0.5, no statistics.
pub fn object_record(name: &str) -> ObjectRecord {
    ObjectRecord {
        name: name.into(),
        file: format!("{name}.obj"),
        mesh_hash: 1,
        object_scale: 1.0,
        friction: 0.5,
        vertex_count: 0,
        face_count: 0,
        area: 0.0,
        volume: 0.0,
        closed: true,
        descriptors: 0,
        warnings: vec![],
        input_hash: 1,
        timings: Default::default(),
    }
}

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

/// A grasp of `preshape` at the identity pose, sample and placement rank 0, with no joint
/// values, contacts or bodies, and the given quality.
pub fn grasp(preshape: &str, stable: bool, epsilon: f64, dissimilarity: f64) -> Grasp {
    Grasp {
        preshape: preshape.into(),
        placement_rank: 0,
        sample: 0,
        pose: Pose::IDENTITY,
        joints: vec![],
        dissimilarity,
        epsilon,
        stable,
        contacts: vec![],
        bodies: vec![],
    }
}

/// Build metadata of the current schema with default parameters, the given (hand, preshapes),
/// no timings, nothing built and nothing failed.
pub fn metadata(hands: &[(&str, &[&str])]) -> BuildMetadata {
    BuildMetadata {
        schema_version: SCHEMA_VERSION,
        builder_version: "test".into(),
        parameters: BuildParameters::default(),
        hands: hands
            .iter()
            .map(|(h, ps)| (h.to_string(), ps.iter().map(|p| p.to_string()).collect()))
            .collect(),
        shard: None,
        started_unix: 0,
        finished_unix: 0,
        wall_seconds: 0.0,
        stages: vec![],
        units_built: 0,
        units_skipped: 0,
        failed: vec![],
    }
}
