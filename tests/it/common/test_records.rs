//! Defaults for the records the CLI and service tests write through the store API, so each
//! test states only the fields it is about (`ObjectRecord { object_scale: 0.5,
//! ..object_record("cube") }`).

use graspdb_schema::{BuildMetadata, BuildParameters, ObjectRecord, SCHEMA_VERSION};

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
