//! A store written with another schema version is refused with a clear error.

use crate::common::*;
use graspdb_schema::SCHEMA_VERSION;
use graspdb_store::keys;
use graspdb_store::{Store, StoreError, StoreWriter};

#[test]
fn pointer_of_another_version_is_refused_by_readers_and_writers() {
    let dir = sample_store();
    let text = pointer_text(dir.path(), 1, 999);
    std::fs::write(dir.path().join("CURRENT"), text).unwrap();
    let e = Store::open(dir.path()).unwrap_err();
    match &e {
        StoreError::SchemaVersion {
            found, expected, ..
        } => {
            assert_eq!((*found, *expected), (999, SCHEMA_VERSION));
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("999"));
    assert!(matches!(
        StoreWriter::begin(dir.path()),
        Err(StoreError::SchemaVersion { .. })
    ));
}

#[test]
fn generation_of_another_version_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    // Both header copies say schema 7, with valid checksums.
    let path = graspdb_store::gen_file::file_path(dir.path(), g);
    let mut b = std::fs::read(&path).unwrap();
    let n = b.len();
    for at in [0, n - 72] {
        b[at + 12..at + 16].copy_from_slice(&7u32.to_le_bytes());
        let crc = crc32fast::hash(&b[at..at + 68]);
        b[at + 68..at + 72].copy_from_slice(&crc.to_le_bytes());
    }
    std::fs::write(&path, b).unwrap();
    assert!(matches!(
        Store::open(dir.path()),
        Err(StoreError::SchemaVersion { found: 7, .. })
    ));
}

#[test]
fn record_of_another_version_with_valid_checksum_is_a_version_error() {
    // Re-frame a payload as the next version with a correct checksum (what a newer graspdb would
    // write): it must not be taken for corruption, nor decoded as this version's type.
    let key = keys::name("sah");
    let bytes = graspdb_store::record::encode("hands", &key, &hand("sah")).unwrap();
    let payload = &bytes[12..];
    // One above this build's version (a literal went stale when the schema moved to 2).
    let newer = SCHEMA_VERSION + 1;
    let mut h = crc32fast::Hasher::new();
    h.update(b"hands");
    h.update(&[0]);
    h.update(&key);
    h.update(&newer.to_le_bytes());
    h.update(payload);
    let mut v2 = b"GDBR".to_vec();
    v2.extend_from_slice(&newer.to_le_bytes());
    v2.extend_from_slice(&h.finalize().to_le_bytes());
    v2.extend_from_slice(payload);
    let r = graspdb_store::record::decode::<graspdb_schema::HandModel>(
        "hands",
        &key,
        &v2,
        std::path::Path::new("gen-1"),
    );
    assert!(matches!(r, Err(StoreError::SchemaVersion { found, .. }) if found == newer));
}
