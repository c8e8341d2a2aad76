//! Small test stores written through the store API, for the CLI tests that need a store of
//! records rather than a real build.

use graspdb_schema::StoredMesh;
use graspdb_store::StoreWriter;
use graspdb_test_records as test_records;

/// Puts one [`test_records::object_record`] per name, with no mesh and no descriptors.
pub fn put_objects(w: &StoreWriter, names: &[&str]) {
    for name in names {
        w.put_object(
            &test_records::object_record(name),
            &StoredMesh::default(),
            &[],
        )
        .unwrap();
    }
}
