//! Store keys: an order-preserving encoding of short tuples of strings and integers.
//!
//! Every sled tree of the store is keyed by a tuple such as `(object, hand, preshape)`. The
//! encoding is chosen so that
//!
//! * the byte order of encoded keys equals the lexicographic order of the tuples (strings by
//!   their UTF-8 bytes, integers numerically), so sled's sorted iteration is tuple order;
//! * the encoding of a tuple's first `n` elements is a byte prefix of the encoding of every
//!   longer tuple that starts with them, and of nothing else, so a sled prefix scan over
//!   `(object, hand)` returns exactly the keys of that object and hand (all preshapes).
//!
//! Element encoding (after FoundationDB's tuple layer, with a different escape):
//!
//! | element | bytes |
//! |---|---|
//! | string | `0x02`, the UTF-8 bytes with `0x00` written `0x01 0x01` and `0x01` written `0x01 0x02`, then `0x00` |
//! | u32 | `0x03`, 4 bytes big-endian |
//!
//! The terminator `0x00` never occurs inside an encoded string and sorts below every byte that
//! does, so `"a" < "a\0" < "a\x01" < "ab"` holds for the encodings too, and no string's encoding
//! is a prefix of another's. (FoundationDB's `0x00 0xFF` escape makes `("")` a byte prefix of
//! `("\0")`, which would let a prefix scan return another name's keys.)

use std::fmt;

const TAG_STR: u8 = 0x02;
const TAG_U32: u8 = 0x03;

/// One element of a key tuple, borrowed for encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum KeyPart<'a> {
    Str(&'a str),
    U32(u32),
}

/// One decoded element of a key tuple.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum OwnedKeyPart {
    Str(String),
    U32(u32),
}

impl fmt::Display for OwnedKeyPart {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OwnedKeyPart::Str(s) => write!(f, "{s:?}"),
            OwnedKeyPart::U32(n) => write!(f, "{n}"),
        }
    }
}

/// A key that does not decode (stored bytes are damaged or not written by [`encode`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    #[error("key byte {offset}: unknown element tag {tag:#04x}")]
    UnknownTag { offset: usize, tag: u8 },
    #[error("key byte {offset}: element truncated")]
    Truncated { offset: usize },
    #[error("key byte {offset}: string element is not UTF-8")]
    NotUtf8 { offset: usize },
    #[error("key byte {offset}: bad escape after 0x01")]
    BadEscape { offset: usize },
}

/// Appends the encoding of one element to `out`.
pub fn push(out: &mut Vec<u8>, part: KeyPart<'_>) {
    match part {
        KeyPart::Str(s) => {
            out.push(TAG_STR);
            for &b in s.as_bytes() {
                match b {
                    0x00 => out.extend_from_slice(&[0x01, 0x01]),
                    0x01 => out.extend_from_slice(&[0x01, 0x02]),
                    _ => out.push(b),
                }
            }
            out.push(0x00);
        }
        KeyPart::U32(n) => {
            out.push(TAG_U32);
            out.extend_from_slice(&n.to_be_bytes());
        }
    }
}

/// Encodes a tuple.
pub fn encode(parts: &[KeyPart<'_>]) -> Vec<u8> {
    let mut out = Vec::with_capacity(parts.len() * 16);
    for &p in parts {
        push(&mut out, p);
    }
    out
}

/// Decodes a key written by [`encode`].
pub fn decode(bytes: &[u8]) -> Result<Vec<OwnedKeyPart>, KeyError> {
    let mut parts = Vec::new();
    let mut i = 0;
    while let Some(&tag) = bytes.get(i) {
        let start = i;
        i += 1;
        match tag {
            TAG_STR => {
                let mut s = Vec::new();
                loop {
                    match bytes.get(i) {
                        None => return Err(KeyError::Truncated { offset: start }),
                        Some(0x00) => {
                            i += 1;
                            break;
                        }
                        Some(0x01) => match bytes.get(i + 1) {
                            Some(0x01) => {
                                s.push(0);
                                i += 2;
                            }
                            Some(0x02) => {
                                s.push(1);
                                i += 2;
                            }
                            _ => return Err(KeyError::BadEscape { offset: i }),
                        },
                        Some(&b) => {
                            s.push(b);
                            i += 1;
                        }
                    }
                }
                let s = String::from_utf8(s).map_err(|_| KeyError::NotUtf8 { offset: start })?;
                parts.push(OwnedKeyPart::Str(s));
            }
            TAG_U32 => {
                let raw = bytes
                    .get(i..i + 4)
                    .ok_or(KeyError::Truncated { offset: start })?;
                let mut b = [0u8; 4];
                b.copy_from_slice(raw);
                parts.push(OwnedKeyPart::U32(u32::from_be_bytes(b)));
                i += 4;
            }
            other => {
                return Err(KeyError::UnknownTag {
                    offset: start,
                    tag: other,
                })
            }
        }
    }
    Ok(parts)
}

/// A human-readable rendering of a key for error messages: `("mug", "sah")`, or the hex bytes
/// when it does not decode.
pub fn display(bytes: &[u8]) -> String {
    match decode(bytes) {
        Ok(parts) => {
            let inner: Vec<String> = parts.iter().map(|p| p.to_string()).collect();
            format!("({})", inner.join(", "))
        }
        Err(_) => bytes.iter().map(|b| format!("{b:02x}")).collect(),
    }
}

/// Key of a one-name record (`hands`, `objects`, `object_meshes`): `(name)`.
pub fn name(name: &str) -> Vec<u8> {
    encode(&[KeyPart::Str(name)])
}

/// Key of a hand patch descriptor: `(hand, preshape)`.
pub fn hand_preshape(hand: &str, preshape: &str) -> Vec<u8> {
    encode(&[KeyPart::Str(hand), KeyPart::Str(preshape)])
}

/// Key of one object patch descriptor: `(object, sample index)`. A scan over [`name`]`(object)`
/// returns the object's descriptors in sample order.
pub fn object_sample(object: &str, sample: u32) -> Vec<u8> {
    encode(&[KeyPart::Str(object), KeyPart::U32(sample)])
}

/// Key of the placements or grasps of one build unit: `(object, hand, preshape)`.
pub fn object_hand_preshape(object: &str, hand: &str, preshape: &str) -> Vec<u8> {
    encode(&[
        KeyPart::Str(object),
        KeyPart::Str(hand),
        KeyPart::Str(preshape),
    ])
}

/// Prefix of every [`object_hand_preshape`] key of one object and hand (all preshapes).
pub fn object_hand_prefix(object: &str, hand: &str) -> Vec<u8> {
    encode(&[KeyPart::Str(object), KeyPart::Str(hand)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaped_zero_orders_between_prefix_and_longer() {
        let a = name("a");
        let a0 = name("a\0");
        let ab = name("ab");
        assert!(a < a0 && a0 < ab);
        assert_eq!(decode(&a0).unwrap(), vec![OwnedKeyPart::Str("a\0".into())]);
    }

    #[test]
    fn prefix_scan_is_exact() {
        let p = object_hand_prefix("mug", "sah");
        assert!(object_hand_preshape("mug", "sah", "open").starts_with(&p));
        assert!(!object_hand_preshape("mug", "sah2", "open").starts_with(&p));
        assert!(!object_hand_preshape("mugs", "sah", "open").starts_with(&p));
    }

    #[test]
    fn display_names_parts() {
        assert_eq!(display(&object_sample("mug", 7)), "(\"mug\", 7)");
        assert_eq!(display(&[0x09]), "09");
    }
}
