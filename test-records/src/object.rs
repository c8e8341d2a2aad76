//! Object records.

use graspdb_schema::ObjectRecord;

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
