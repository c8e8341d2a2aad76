//! The on-disk record format: a small header, then the bincode payload.
//!
//! ```text
//! bytes 0..4   magic b"GDBR"
//! bytes 4..8   schema version, u32 little-endian
//! bytes 8..12  CRC-32 (IEEE) of: tree name, 0x00, key bytes, version bytes, payload
//! bytes 12..   payload: bincode 2 (serde, `config::standard()`)
//! ```
//!
//! The checksum covers the tree and key as well, so a record copied under the wrong key is
//! caught like a flipped byte. Decoding checks the checksum first, then the version, then
//! decodes with a size limit so a damaged length prefix cannot allocate without bound.

use crate::keys;
use crate::StoreError;
use graspdb_schema::SCHEMA_VERSION;
use serde::de::DeserializeOwned;
use serde::Serialize;

const MAGIC: &[u8; 4] = b"GDBR";
const HEADER: usize = 12;
/// Largest payload decoded (bytes). The largest record is a welded object mesh: 256 MiB is far
/// above any mesh a build accepts.
pub const DECODE_LIMIT: usize = 256 * 1024 * 1024;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<DECODE_LIMIT>()
}

fn checksum(tree: &str, key: &[u8], version: u32, payload: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(tree.as_bytes());
    h.update(&[0]);
    h.update(key);
    h.update(&version.to_le_bytes());
    h.update(payload);
    h.finalize()
}

/// Encodes `value` as a record of `tree` at `key`.
pub fn encode<T: Serialize>(tree: &str, key: &[u8], value: &T) -> Result<Vec<u8>, StoreError> {
    let payload =
        bincode::serde::encode_to_vec(value, bincode::config::standard()).map_err(|e| {
            StoreError::Encode {
                tree: tree.to_string(),
                key: keys::display(key),
                reason: e.to_string(),
            }
        })?;
    Ok(frame(tree, key, SCHEMA_VERSION, &payload))
}

/// Frames an already-encoded payload (used when re-keying is not involved: copies and merges
/// re-verify and re-frame nothing, they copy whole records).
pub(crate) fn frame(tree: &str, key: &[u8], version: u32, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&checksum(tree, key, version, payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

fn corrupt(
    tree: &str,
    key: &[u8],
    path: &std::path::Path,
    reason: impl Into<String>,
) -> StoreError {
    StoreError::Corrupt {
        path: path.to_path_buf(),
        tree: tree.to_string(),
        key: keys::display(key),
        reason: reason.into(),
    }
}

/// Checks a stored record's header and checksum and returns its payload.
///
/// A record of another schema version (with a valid checksum) is a
/// [`StoreError::SchemaVersion`]; anything damaged is [`StoreError::Corrupt`].
pub fn verify<'a>(
    tree: &str,
    key: &[u8],
    bytes: &'a [u8],
    path: &std::path::Path,
) -> Result<&'a [u8], StoreError> {
    if bytes.len() < HEADER {
        return Err(corrupt(
            tree,
            key,
            path,
            format!("record is {} bytes, shorter than its header", bytes.len()),
        ));
    }
    let (head, payload) = bytes.split_at(HEADER);
    if &head[0..4] != MAGIC {
        return Err(corrupt(tree, key, path, "bad record magic"));
    }
    let version = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
    let stored = u32::from_le_bytes([head[8], head[9], head[10], head[11]]);
    if checksum(tree, key, version, payload) != stored {
        return Err(corrupt(tree, key, path, "checksum mismatch"));
    }
    if version != SCHEMA_VERSION {
        return Err(StoreError::SchemaVersion {
            path: path.to_path_buf(),
            found: version,
            expected: SCHEMA_VERSION,
        });
    }
    Ok(payload)
}

/// Verifies and decodes a stored record.
pub fn decode<T: DeserializeOwned>(
    tree: &str,
    key: &[u8],
    bytes: &[u8],
    path: &std::path::Path,
) -> Result<T, StoreError> {
    let payload = verify(tree, key, bytes, path)?;
    let (value, used) = bincode::serde::decode_from_slice(payload, config())
        .map_err(|e| corrupt(tree, key, path, format!("payload does not decode: {e}")))?;
    if used != payload.len() {
        return Err(corrupt(
            tree,
            key,
            path,
            format!("{} trailing bytes after the payload", payload.len() - used),
        ));
    }
    Ok(value)
}
