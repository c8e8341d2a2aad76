//! Content hashes for incremental builds: FNV-1a 64 over bytes, and over the canonical bincode
//! encoding of a serde value.
//!
//! FNV-1a is not cryptographic; it only has to tell "same input" from "changed input" across
//! runs and machines, and it is stable (unlike `std`'s `DefaultHasher`, which may change between
//! Rust releases). 64 bits make an accidental collision among a store's few thousand inputs
//! vanishingly unlikely (~n²/2⁶⁵).

use serde::Serialize;

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// An incremental FNV-1a 64 hasher.
#[derive(Debug, Clone, Copy)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Fnv64(OFFSET)
    }
}

impl Fnv64 {
    pub fn new() -> Self {
        Self::default()
    }
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(PRIME);
        }
        self
    }
    /// Feeds a length-prefixed byte string (so `("ab","c")` and `("a","bc")` differ).
    pub fn write_field(&mut self, bytes: &[u8]) -> &mut Self {
        self.write(&(bytes.len() as u64).to_le_bytes());
        self.write(bytes)
    }
    /// Feeds a u64 (little-endian).
    pub fn write_u64(&mut self, v: u64) -> &mut Self {
        self.write(&v.to_le_bytes())
    }
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// FNV-1a 64 of `bytes`.
pub fn hash_bytes(bytes: &[u8]) -> u64 {
    Fnv64::new().write(bytes).finish()
}

/// Hash of a serde value through its bincode (standard config) encoding, which is canonical
/// for the types the store uses (no maps with unordered keys: `BTreeMap` only).
pub fn hash_value<T: Serialize>(value: &T) -> u64 {
    match bincode::serde::encode_to_vec(value, bincode::config::standard()) {
        Ok(bytes) => hash_bytes(&bytes),
        // Unencodable values cannot be stored either; hash their absence deterministically.
        Err(_) => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_reference_vectors() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(hash_bytes(b""), 0xcbf29ce484222325);
        assert_eq!(hash_bytes(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(hash_bytes(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn fields_are_delimited() {
        let a = Fnv64::new().write_field(b"ab").write_field(b"c").finish();
        let b = Fnv64::new().write_field(b"a").write_field(b"bc").finish();
        assert_ne!(a, b);
    }
}
