//! The key encoding preserves tuple order and round-trips (schema/src/keys.rs).

use graspdb_store::keys::{self, KeyPart, OwnedKeyPart};
use proptest::prelude::*;

fn part() -> impl Strategy<Value = OwnedKeyPart> {
    prop_oneof![
        // Include NUL and the tag bytes, the hard cases for the escaping.
        "[a\u{0}\u{1}\u{2}\u{3}\u{ff}b]{0,6}".prop_map(OwnedKeyPart::Str),
        any::<u32>().prop_map(OwnedKeyPart::U32),
    ]
}

fn enc(t: &[OwnedKeyPart]) -> Vec<u8> {
    let parts: Vec<KeyPart<'_>> = t
        .iter()
        .map(|p| match p {
            OwnedKeyPart::Str(s) => KeyPart::Str(s),
            OwnedKeyPart::U32(n) => KeyPart::U32(*n),
        })
        .collect();
    keys::encode(&parts)
}

/// Tuple order with strings compared by UTF-8 bytes (as sled compares keys).
fn tuple_cmp(a: &[OwnedKeyPart], b: &[OwnedKeyPart]) -> std::cmp::Ordering {
    for (x, y) in a.iter().zip(b) {
        let o = match (x, y) {
            (OwnedKeyPart::Str(x), OwnedKeyPart::Str(y)) => x.as_bytes().cmp(y.as_bytes()),
            (OwnedKeyPart::U32(x), OwnedKeyPart::U32(y)) => x.cmp(y),
            (OwnedKeyPart::Str(_), OwnedKeyPart::U32(_)) => std::cmp::Ordering::Less,
            (OwnedKeyPart::U32(_), OwnedKeyPart::Str(_)) => std::cmp::Ordering::Greater,
        };
        if o.is_ne() {
            return o;
        }
    }
    a.len().cmp(&b.len())
}

proptest! {
    #[test]
    fn encoding_preserves_order(a in proptest::collection::vec(part(), 0..4),
                                b in proptest::collection::vec(part(), 0..4)) {
        prop_assert_eq!(enc(&a).cmp(&enc(&b)), tuple_cmp(&a, &b));
    }

    #[test]
    fn encoding_round_trips_and_prefixes_exactly(a in proptest::collection::vec(part(), 0..4),
                                                 b in proptest::collection::vec(part(), 0..4)) {
        prop_assert_eq!(keys::decode(&enc(&a)).unwrap(), a.clone());
        // enc(a) is a prefix of enc(b) exactly when a is a prefix of b.
        let is_prefix = b.len() >= a.len() && b[..a.len()] == a[..];
        prop_assert_eq!(enc(&b).starts_with(&enc(&a)), is_prefix);
    }

    #[test]
    fn decoding_random_bytes_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..40)) {
        let _ = keys::decode(&bytes);
        let _ = keys::display(&bytes);
    }
}
