//! Damaged records are detected by their checksum and reported, never served.

use crate::common::*;
use graspdb_store::keys;
use graspdb_store::{record, Store, StoreError, StoreWriter};
use proptest::prelude::*;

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

/// Asserts that a damaged record's error names its tree, its key `name` and `file`.
fn assert_names_the_record(reason: &str, tree: &str, name: &str, file: &std::path::Path) {
    assert!(reason.contains(&format!("`{tree}`")), "{reason}");
    assert!(reason.contains(&format!("{name:?}")), "{reason}");
    assert!(reason.contains(&file.display().to_string()), "{reason}");
    assert!(reason.contains("checksum mismatch"), "{reason}");
}

/// Regression: one damaged hand record made `Store::hands` (and so `list`, `query` and the
/// service's index load) fail for every hand, with an error that named no file.
#[test]
fn damaged_hand_record_costs_only_that_hand_and_names_the_generation_file() {
    let dir = tempfile::tempdir().unwrap();
    let w = StoreWriter::begin(dir.path()).unwrap();
    for name in ["duo", "sah"] {
        w.put_hand(&hand(name)).unwrap();
    }
    let g = w.commit(&metadata()).unwrap();
    flip(dir.path(), g, "hands", &keys::name("duo"), 20);

    let s = Store::open(dir.path()).unwrap();
    let (good, bad) = s.hands_checked();
    assert_eq!(good, vec![hand("sah")]);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert_eq!(bad[0].name.as_deref(), Some("duo"));
    let file = graspdb_store::gen_file::file_path(dir.path(), g);
    let e = s.hand("duo").unwrap_err().to_string();
    for reason in [bad[0].reason.clone(), s.hands().unwrap_err().to_string(), e] {
        assert_names_the_record(&reason, "hands", "duo", &file);
    }
    assert_eq!(s.hand("sah").unwrap(), Some(hand("sah")));
}

/// Regression: one damaged object record made `Store::objects` (and so `list`, `query` of an
/// unknown name and the service's index load) fail for every object.
#[test]
fn damaged_object_record_costs_only_that_object_and_names_the_generation_file() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    flip(dir.path(), g, "objects", &keys::name("box"), 20);

    let s = Store::open(dir.path()).unwrap();
    let (good, bad) = s.objects_checked();
    let names: Vec<&str> = good.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["mug"]);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert_eq!(bad[0].name.as_deref(), Some("box"));
    let file = graspdb_store::gen_file::file_path(dir.path(), g);
    let e = s.object("box").unwrap_err().to_string();
    for reason in [
        bad[0].reason.clone(),
        s.objects().unwrap_err().to_string(),
        e,
    ] {
        assert_names_the_record(&reason, "objects", "box", &file);
    }
    assert_eq!(s.object("mug").unwrap().map(|o| o.name), Some("mug".into()));
}

#[test]
fn damaged_header_and_moved_record_are_detected() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    // Magic and checksum bytes.
    flip(dir.path(), g, "objects", &keys::name("mug"), 1);
    flip(dir.path(), g, "object_meshes", &keys::name("box"), 9);
    let s = Store::open(dir.path()).unwrap();
    assert!(s.fallback_note().is_some(), "no intact generation: said so");
    assert!(matches!(s.object("mug"), Err(StoreError::Corrupt { .. })));
    assert!(matches!(
        s.object_mesh("box"),
        Err(StoreError::Corrupt { .. })
    ));
    // A valid record framed under another key fails: the checksum covers the key.
    let bytes = record::encode("hands", &keys::name("sah"), &hand("sah")).unwrap();
    assert!(matches!(
        record::verify(
            "hands",
            &keys::name("other"),
            &bytes,
            std::path::Path::new("x")
        ),
        Err(StoreError::Corrupt { .. })
    ));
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
    // No intact generation holds box: all of box is left out, for the build to rebuild, and
    // commit refuses while it is missing.
    assert_eq!(w.results_hash("box", "sah", "closed").unwrap(), None);
    assert_eq!(w.object("box").unwrap(), None);
    assert_eq!(w.results_hash("mug", "sah", "open").unwrap(), Some(99));
    assert_eq!(w.unrecovered().len(), 1);
    let e = w.commit(&metadata()).unwrap_err();
    assert!(e.to_string().contains("object `box`"), "{e}");
    assert_eq!(Store::current_generation_id(dir.path()).unwrap(), Some(g));
    // Rebuilt: published.
    let w = StoreWriter::begin(dir.path()).unwrap();
    let (rec, mesh, d) = object("box", 3);
    w.put_object(&rec, &mesh, &d).unwrap();
    assert_eq!(w.commit(&metadata()).unwrap(), g + 1);
    assert!(Store::open(dir.path()).unwrap().verify().is_ok());
}

#[test]
fn damaged_object_is_taken_from_an_older_generation_where_it_is_the_same() {
    let dir = sample_store();
    let g = build_sample(dir.path());
    assert_eq!(g, 2);
    let before = Store::open(dir.path()).unwrap().content().unwrap();
    flip(
        dir.path(),
        g,
        "object_patches",
        &keys::object_sample("mug", 1),
        20,
    );
    let s = Store::open(dir.path()).unwrap();
    assert_eq!(
        s.generation(),
        1,
        "readers fall back to the intact generation"
    );
    assert!(s.fallback_note().unwrap().contains("generation 2"));
    let w = StoreWriter::begin(dir.path()).unwrap();
    assert_eq!(w.dropped_corrupt(), 1);
    assert!(w.unrecovered().is_empty());
    let g3 = w.commit(&metadata()).unwrap();
    let after = Store::open(dir.path()).unwrap();
    assert_eq!(after.generation(), g3);
    assert_eq!(after.content().unwrap(), before, "nothing lost");
}

#[test]
fn one_flipped_byte_anywhere_damages_at_most_one_record() {
    let dir = tempfile::tempdir().unwrap();
    let g = build_sample(dir.path());
    let path = graspdb_store::gen_file::file_path(dir.path(), g);
    let len = std::fs::metadata(&path).unwrap().len() as usize;
    let clean = std::fs::read(&path).unwrap();
    for off in (0..len)
        .step_by((len / 400).max(1))
        .chain([0, 8, 71, len - 1, len - 72])
    {
        std::fs::write(&path, &clean).unwrap();
        flip_at(dir.path(), g, off);
        let f = graspdb_store::gen_file::GenFile::read(&path)
            .unwrap_or_else(|e| panic!("offset {off}: {e}"));
        assert!(f.damaged.len() <= 1, "offset {off}: {:?}", f.damaged);
    }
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

/// The default-hand rule the CLI and the service share: the first name over intact and damaged
/// hands together, so a damaged first hand is the default (and refused), never the next one.
#[test]
fn default_hand_is_the_first_name_over_intact_and_damaged_hands() {
    use graspdb_store::reader::{default_hand, DefaultHand};
    let cases = [
        (None, None, DefaultHand::Missing),
        (Some("sah"), None, DefaultHand::Intact),
        (None, Some("duo"), DefaultHand::Damaged),
        (Some("sah"), Some("duo"), DefaultHand::Damaged),
        (Some("duo"), Some("sah"), DefaultHand::Intact),
    ];
    for (intact, damaged, want) in cases {
        assert_eq!(
            default_hand(intact, damaged),
            want,
            "{intact:?} {damaged:?}"
        );
    }
}
