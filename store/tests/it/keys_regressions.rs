//! Regression: with FoundationDB's `0x00 0xFF` escape, the key of `("")` was a byte prefix of
//! the key of `("\0")`, so a prefix scan for one name could return another name's records.

use graspdb_store::keys::{self, KeyPart};

#[test]
fn empty_name_key_is_not_a_prefix_of_a_nul_name_key() {
    let empty = keys::encode(&[KeyPart::Str("")]);
    let nul = keys::encode(&[KeyPart::Str("\0")]);
    let one = keys::encode(&[KeyPart::Str("\u{1}")]);
    assert!(!nul.starts_with(&empty));
    assert!(!one.starts_with(&empty));
    assert!(empty < nul && nul < one);
    assert!(one < keys::encode(&[KeyPart::Str("\u{2}")]));
    for k in [&empty, &nul, &one] {
        let round = keys::decode(k).unwrap();
        assert_eq!(
            keys::encode(&[match &round[0] {
                keys::OwnedKeyPart::Str(s) => KeyPart::Str(s),
                keys::OwnedKeyPart::U32(n) => KeyPart::U32(*n),
            }]),
            *k
        );
    }
}
