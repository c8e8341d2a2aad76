//! Build metadata.

use graspdb_schema::{BuildMetadata, BuildParameters, SCHEMA_VERSION};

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
