//! Damaged records are detected by their checksum and reported, never served.

mod common;
use common::*;
use graspdb_schema::keys;
use graspdb_store::{generation, record, Store, StoreError, StoreWriter};
use proptest::prelude::*;

/// Flips one byte of the record at `key` in `tree` of generation `g`, directly in sled.
fn flip(dir: &std::path::Path, g: u64, tree: &str, key: &[u8], at: usize) {
    let db = sled::open(generation::generation_dir(dir, g)).unwrap();
    let t = db.open_tree(tree).unwrap();
    let mut v = t.get(key).unwrap().unwrap().to_vec();
    let i = at % v.len();
    v[i] ^= 0x10;
    t.insert(key, v).unwrap();
    db.flush().unwrap();
}

#[test]
fn flipped_grasp_byte_is_reported_with_tree_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    let key = keys::object_hand_preshape("mug", "sah", "open");
    flip(dir.path(), g, "grasps", &key, 40);
    let s = Store::open(dir.path()).unwrap();
    match s.grasps("mug", "sah") {
        Err(StoreError::Corrupt { tree, key, .. }) => {
            assert_eq!(tree, "grasps");
            assert_eq!(key, "(\"mug\", \"sah\", \"open\")");
        }
        other => panic!("expected Corrupt, got {other:?}"),
    }
    // Other objects are still served; verify() finds the damage.
    assert_eq!(s.grasps("box", "sah").unwrap().len(), 4);
    assert!(matches!(s.verify(), Err(StoreError::Corrupt { .. })));
}

#[test]
fn damaged_header_and_moved_record_are_detected() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    // Magic and checksum bytes.
    flip(dir.path(), g, "objects", &keys::name("mug"), 1);
    flip(dir.path(), g, "object_meshes", &keys::name("box"), 9);
    // A valid record copied under another key: the checksum covers the key.
    {
        let db = sled::open(generation::generation_dir(dir.path(), g)).unwrap();
        let t = db.open_tree("hands").unwrap();
        let v = t.get(keys::name("sah")).unwrap().unwrap();
        t.insert(keys::name("other"), v).unwrap();
        db.flush().unwrap();
    }
    let s = Store::open(dir.path()).unwrap();
    assert!(matches!(s.object("mug"), Err(StoreError::Corrupt { .. })));
    assert!(matches!(
        s.object_mesh("box"),
        Err(StoreError::Corrupt { .. })
    ));
    assert!(matches!(s.hands(), Err(StoreError::Corrupt { .. })));
}

#[test]
fn next_generation_drops_damaged_records_so_they_are_rebuilt() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    flip(
        dir.path(),
        g,
        "grasps",
        &keys::object_hand_preshape("box", "sah", "closed"),
        30,
    );
    let w = StoreWriter::begin(dir.path()).unwrap();
    assert_eq!(w.dropped_corrupt(), 1);
    assert_eq!(w.results_hash("box", "sah", "closed").unwrap(), None);
    assert_eq!(w.results_hash("box", "sah", "open").unwrap(), Some(99));
}

proptest! {
    // CRC-32 detects every single-bit error, so every one-bit flip anywhere in a record is
    // caught (analytic property of the code, not of this implementation's output).
    #[test]
    fn any_single_bit_flip_is_detected(bit in 0usize..10_000, n in 0u32..4) {
        let key = keys::object_hand_preshape("o", "h", "p");
        let mut bytes = record::encode("grasps", &key, &set("o", "h", "p", n)).unwrap();
        let b = bit % (bytes.len() * 8);
        bytes[b / 8] ^= 1 << (b % 8);
        let r = record::decode::<graspdb_schema::store_records::GraspSet>(
            "grasps", &key, &bytes, std::path::Path::new("x"));
        let corrupt = matches!(r, Err(StoreError::Corrupt { .. }));
        prop_assert!(corrupt);
    }

    #[test]
    fn random_bytes_never_decode_or_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let r = record::decode::<graspdb_schema::store_records::GraspSet>(
            "grasps", b"k", &bytes, std::path::Path::new("x"));
        prop_assert!(r.is_err());
    }
}
