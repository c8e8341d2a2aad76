//! The published generation file, `generations/gen-<N>.gdb`: immutable once renamed into
//! place, read by readers with plain reads (never opened for writing).
//!
//! ```text
//! header        72 bytes (below)
//! records       framed records back to back (crate::record: magic, version, CRC-32, payload)
//! index         entries sorted by (tree, key): tree u8 | key length u32 | key | offset u64 | length u64
//! index copy    the same bytes again
//! header copy   the same 72 bytes again, at the very end of the file
//!
//! header: magic b"GRASPGEN" | format u32 | schema u32 | store id [16] | generation u64 |
//!         record count u64 | index offset u64 | index length u64 | index CRC-32 u32 |
//!         header CRC-32 u32 (of the 68 bytes before it); integers little-endian
//! ```
//!
//! Every record carries its own CRC-32 over tree, key, version and payload, so a damaged
//! record is found and named and costs only itself. The header and the index are stored
//! twice, each copy with its checksum, so one damaged byte anywhere in the file damages at
//! most one record: the file's structure (which records exist, where) always survives it.
//! A truncated file fails the length check and is unreadable as a whole.

use crate::identity::StoreId;
use crate::keys;
use crate::record;
use crate::trees;
use crate::StoreError;
use graspdb_schema::SCHEMA_VERSION;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"GRASPGEN";
/// Version of this file layout (not of the records' schema, which the header also carries).
pub const FORMAT_VERSION: u32 = 1;
const HEADER_LEN: usize = 72;
/// Largest file a reader loads (bytes): far above any store a build makes, and a bound on
/// what a damaged length can make a reader allocate.
pub const MAX_FILE: u64 = 16 * 1024 * 1024 * 1024;

/// The header's fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub format: u32,
    pub schema: u32,
    pub store_id: StoreId,
    pub generation: u64,
    pub records: u64,
    index_offset: u64,
    index_len: u64,
    index_crc: u32,
}

impl Header {
    fn encode(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[0..8].copy_from_slice(MAGIC);
        b[8..12].copy_from_slice(&self.format.to_le_bytes());
        b[12..16].copy_from_slice(&self.schema.to_le_bytes());
        b[16..32].copy_from_slice(&self.store_id.0);
        b[32..40].copy_from_slice(&self.generation.to_le_bytes());
        b[40..48].copy_from_slice(&self.records.to_le_bytes());
        b[48..56].copy_from_slice(&self.index_offset.to_le_bytes());
        b[56..64].copy_from_slice(&self.index_len.to_le_bytes());
        b[64..68].copy_from_slice(&self.index_crc.to_le_bytes());
        let crc = crc32fast::hash(&b[0..68]);
        b[68..72].copy_from_slice(&crc.to_le_bytes());
        b
    }

    fn decode(b: &[u8]) -> Result<Header, String> {
        if b.len() != HEADER_LEN {
            return Err("short header".into());
        }
        if &b[0..8] != MAGIC {
            return Err("bad magic (not a graspdb generation file)".into());
        }
        let u32_at = |i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap_or([0; 4]));
        let u64_at = |i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap_or([0; 8]));
        if crc32fast::hash(&b[0..68]) != u32_at(68) {
            return Err("header checksum mismatch".into());
        }
        let mut id = [0u8; 16];
        id.copy_from_slice(&b[16..32]);
        Ok(Header {
            format: u32_at(8),
            schema: u32_at(12),
            store_id: StoreId(id),
            generation: u64_at(32),
            records: u64_at(40),
            index_offset: u64_at(48),
            index_len: u64_at(56),
            index_crc: u32_at(64),
        })
    }
}

/// `dir/generations`.
pub fn generations_dir(dir: &Path) -> PathBuf {
    dir.join("generations")
}

/// `dir/generations/gen-<N>.gdb` (six digits at least, so names sort by number).
pub fn file_path(dir: &Path, generation: u64) -> PathBuf {
    generations_dir(dir).join(format!("gen-{generation:06}.gdb"))
}

/// The generation number in a file name `gen-<N>.gdb`.
pub fn parse_file_name(name: &str) -> Option<u64> {
    name.strip_prefix("gen-")?
        .strip_suffix(".gdb")?
        .parse::<u64>()
        .ok()
}

/// tree → key → byte range of the framed record in the file.
pub(crate) type Index = BTreeMap<&'static str, BTreeMap<Vec<u8>, Range<usize>>>;

/// A record that failed its checksum (or framing) in a generation file.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct DamagedRecord {
    pub tree: String,
    /// The key, displayed (`keys::display`).
    pub key: String,
    #[serde(skip)]
    pub raw_key: Vec<u8>,
    pub reason: String,
}

/// One generation file, read and checked: every record's checksum has been verified.
#[derive(Debug, Clone)]
pub struct GenFile {
    pub path: PathBuf,
    pub header: Header,
    bytes: Vec<u8>,
    /// tree → key → byte range of the framed record.
    pub(crate) trees: Index,
    /// Records that failed verification (their ranges stay in `trees`; decoding them fails).
    pub damaged: Vec<DamagedRecord>,
    /// Notes on a damaged header or index copy that the other copy replaced.
    pub repaired_copies: Vec<String>,
}

fn unreadable(path: &Path, reason: impl Into<String>) -> StoreError {
    StoreError::Unreadable {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

impl GenFile {
    /// Reads and verifies the generation file at `path` (plain reads; nothing is written).
    ///
    /// Errors: [`StoreError::Unreadable`] when the file's structure (both header copies, or
    /// both index copies) is damaged or the file is truncated, [`StoreError::SchemaVersion`]
    /// for another schema or format version, [`StoreError::Io`] when it cannot be read.
    /// Damaged records are not an error: they are listed in [`GenFile::damaged`].
    pub fn read(path: &Path) -> Result<GenFile, StoreError> {
        let meta = fs::metadata(path).map_err(|e| StoreError::io(path, e))?;
        if !meta.is_file() {
            return Err(unreadable(path, "not a regular file"));
        }
        if meta.len() > MAX_FILE {
            return Err(unreadable(
                path,
                format!("{} bytes, larger than any store", meta.len()),
            ));
        }
        let bytes = fs::read(path).map_err(|e| StoreError::io(path, e))?;
        GenFile::parse(path, bytes)
    }

    /// Reads only the header (cheap: 72 bytes, falling back to the copy at the end).
    pub fn read_header(path: &Path) -> Result<Header, StoreError> {
        use std::io::Read;
        let mut f = File::open(path).map_err(|e| StoreError::io(path, e))?;
        let mut b = [0u8; HEADER_LEN];
        let first = f
            .read_exact(&mut b)
            .map_err(|e| e.to_string())
            .and_then(|_| Header::decode(&b));
        match first {
            Ok(h) => Ok(h),
            Err(_) => {
                f.seek(SeekFrom::End(-(HEADER_LEN as i64)))
                    .and_then(|_| f.read_exact(&mut b))
                    .map_err(|e| StoreError::io(path, e))?;
                Header::decode(&b).map_err(|r| unreadable(path, format!("both headers: {r}")))
            }
        }
    }

    fn parse(path: &Path, bytes: Vec<u8>) -> Result<GenFile, StoreError> {
        let len = bytes.len();
        if len < 2 * HEADER_LEN {
            return Err(unreadable(
                path,
                format!("{len} bytes, shorter than its two headers (truncated)"),
            ));
        }
        let mut repaired = Vec::new();
        let header = match Header::decode(&bytes[..HEADER_LEN]) {
            Ok(h) => h,
            Err(first) => match Header::decode(&bytes[len - HEADER_LEN..]) {
                Ok(h) => {
                    repaired.push(format!("first header damaged ({first}), its copy used"));
                    h
                }
                Err(second) => {
                    return Err(unreadable(
                        path,
                        format!("header damaged ({first}) and its copy too ({second})"),
                    ))
                }
            },
        };
        if header.format != FORMAT_VERSION || header.schema != SCHEMA_VERSION {
            return Err(StoreError::SchemaVersion {
                path: path.to_path_buf(),
                found: if header.schema != SCHEMA_VERSION {
                    header.schema
                } else {
                    header.format
                },
                expected: SCHEMA_VERSION,
            });
        }
        let (off, ilen) = (header.index_offset, header.index_len);
        let expected_len = off
            .checked_add(ilen.saturating_mul(2))
            .and_then(|v| v.checked_add(HEADER_LEN as u64));
        if expected_len != Some(len as u64) || off < HEADER_LEN as u64 {
            return Err(unreadable(
                path,
                format!(
                    "{len} bytes, but its header describes {} (truncated or damaged)",
                    expected_len.map_or("an impossible size".to_string(), |v| v.to_string())
                ),
            ));
        }
        let (off, ilen) = (off as usize, ilen as usize);
        let copies = [off..off + ilen, off + ilen..off + 2 * ilen];
        let mut index = None;
        for (i, r) in copies.iter().enumerate() {
            if crc32fast::hash(&bytes[r.clone()]) == header.index_crc {
                index = Some(r.clone());
                if i == 1 {
                    repaired.push("first index copy damaged, the second used".to_string());
                }
                break;
            }
        }
        let Some(index) = index else {
            return Err(unreadable(path, "both index copies fail their checksum"));
        };
        if repaired.is_empty() && bytes[..HEADER_LEN] != bytes[len - HEADER_LEN..] {
            repaired.push("the header copy at the end is damaged".to_string());
        }
        if bytes[copies[0].clone()] != bytes[copies[1].clone()] && index == copies[0] {
            repaired.push("the second index copy is damaged".to_string());
        }
        let trees = parse_index(&bytes[index], off, header.records)
            .map_err(|r| unreadable(path, format!("index: {r}")))?;
        let mut damaged = Vec::new();
        for (name, t) in &trees {
            for (k, r) in t {
                if let Err(e) = record::verify(name, k, &bytes[r.clone()], path) {
                    damaged.push(DamagedRecord {
                        tree: name.to_string(),
                        key: keys::display(k),
                        raw_key: k.clone(),
                        reason: match e {
                            StoreError::Corrupt { reason, .. } => reason,
                            other => other.to_string(),
                        },
                    });
                }
            }
        }
        Ok(GenFile {
            path: path.to_path_buf(),
            header,
            bytes,
            trees,
            damaged,
            repaired_copies: repaired,
        })
    }

    /// One line on what is damaged ("intact" when nothing is).
    pub fn damage_summary(&self) -> String {
        match (self.damaged.first(), self.repaired_copies.first()) {
            (Some(d), _) => format!(
                "{} damaged record(s) (first: tree `{}` key {}: {})",
                self.damaged.len(),
                d.tree,
                d.key,
                d.reason
            ),
            (None, Some(r)) => r.clone(),
            (None, None) => "intact".to_string(),
        }
    }

    /// Whether every byte checks out: every record passed its checksum, and both copies of
    /// the header and of the index are intact.
    pub fn intact(&self) -> bool {
        self.damaged.is_empty() && self.repaired_copies.is_empty()
    }

    /// The generation number.
    pub fn generation(&self) -> u64 {
        self.header.generation
    }

    /// The framed bytes of one record.
    pub fn raw(&self, tree: &str, key: &[u8]) -> Option<&[u8]> {
        self.trees
            .get(tree)
            .and_then(|t| t.get(key))
            .map(|r| &self.bytes[r.clone()])
    }

    /// Every record of one tree: key, framed bytes (in key order).
    pub fn records<'a>(&'a self, tree: &str) -> impl Iterator<Item = (&'a [u8], &'a [u8])> + 'a {
        self.trees
            .get(tree)
            .into_iter()
            .flat_map(|t| t.iter())
            .map(|(k, r)| (k.as_slice(), &self.bytes[r.clone()]))
    }

    /// Where one record's framed bytes lie in the file (for tools and fault tests).
    pub fn record_span(&self, tree: &str, key: &[u8]) -> Option<Range<usize>> {
        self.trees.get(tree).and_then(|t| t.get(key)).cloned()
    }

    /// The file's length in bytes.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Whether the file is empty (never, for a file that parsed).
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// Whether the record is listed as damaged.
    pub fn is_damaged(&self, tree: &str, key: &[u8]) -> bool {
        self.damaged
            .iter()
            .any(|d| d.tree == tree && d.raw_key == key)
    }
}

fn parse_index(b: &[u8], records_end: usize, count: u64) -> Result<Index, String> {
    let mut out = Index::new();
    let mut i = 0usize;
    let mut n = 0u64;
    let take = |i: &mut usize, k: usize| -> Result<&[u8], String> {
        let end = i
            .checked_add(k)
            .filter(|&e| e <= b.len())
            .ok_or("entry runs past the index")?;
        let s = &b[*i..end];
        *i = end;
        Ok(s)
    };
    while i < b.len() {
        let t = take(&mut i, 1)?[0] as usize;
        let tree = *trees::ALL.get(t).ok_or(format!("unknown tree id {t}"))?;
        let klen = u32::from_le_bytes(take(&mut i, 4)?.try_into().map_err(|_| "key length")?);
        let key = take(&mut i, klen as usize)?.to_vec();
        let off = u64::from_le_bytes(take(&mut i, 8)?.try_into().map_err(|_| "offset")?);
        let len = u64::from_le_bytes(take(&mut i, 8)?.try_into().map_err(|_| "length")?);
        let end = off.checked_add(len).ok_or("record range overflows")?;
        if off < HEADER_LEN as u64 || end > records_end as u64 {
            return Err(format!(
                "record {} lies outside the records",
                keys::display(&key)
            ));
        }
        out.entry(tree)
            .or_default()
            .insert(key, off as usize..end as usize);
        n += 1;
    }
    if n != count {
        return Err(format!("{n} entries, the header says {count}"));
    }
    Ok(out)
}

/// Writes a generation file: to `<path>.tmp`, fsynced, renamed into place, the directory
/// fsynced. `records` yields (tree, key, framed record) sorted by tree then key. On any
/// error the temporary file is removed and nothing is left behind.
pub fn write<I>(
    dir: &Path,
    generation: u64,
    store_id: StoreId,
    records: I,
) -> Result<PathBuf, StoreError>
where
    I: IntoIterator<Item = Result<(&'static str, Vec<u8>, Vec<u8>), StoreError>>,
{
    let gdir = generations_dir(dir);
    fs::create_dir_all(&gdir).map_err(|e| StoreError::io(&gdir, e))?;
    let path = file_path(dir, generation);
    let tmp = path.with_extension("gdb.tmp");
    let result = write_tmp(&tmp, generation, store_id, records).and_then(|_| {
        fs::rename(&tmp, &path).map_err(|e| StoreError::io(&path, e))?;
        crate::generation::fsync_dir(&gdir)
    });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map(|_| path)
}

fn write_tmp<I>(
    tmp: &Path,
    generation: u64,
    store_id: StoreId,
    records: I,
) -> Result<(), StoreError>
where
    I: IntoIterator<Item = Result<(&'static str, Vec<u8>, Vec<u8>), StoreError>>,
{
    let io = |e| StoreError::io(tmp, e);
    let file = File::create(tmp).map_err(io)?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    w.write_all(&[0u8; HEADER_LEN]).map_err(io)?;
    let mut pos = HEADER_LEN as u64;
    let mut index = Vec::new();
    let mut count = 0u64;
    for r in records {
        let (tree, key, value) = r?;
        let t = trees::ALL
            .iter()
            .position(|x| *x == tree)
            .ok_or_else(|| unreadable(tmp, format!("unknown tree {tree}")))?;
        w.write_all(&value).map_err(io)?;
        index.push(t as u8);
        index.extend_from_slice(&(key.len() as u32).to_le_bytes());
        index.extend_from_slice(&key);
        index.extend_from_slice(&pos.to_le_bytes());
        index.extend_from_slice(&(value.len() as u64).to_le_bytes());
        pos += value.len() as u64;
        count += 1;
    }
    w.write_all(&index).map_err(io)?;
    w.write_all(&index).map_err(io)?;
    let header = Header {
        format: FORMAT_VERSION,
        schema: SCHEMA_VERSION,
        store_id,
        generation,
        records: count,
        index_offset: pos,
        index_len: index.len() as u64,
        index_crc: crc32fast::hash(&index),
    }
    .encode();
    w.write_all(&header).map_err(io)?;
    let mut file = w.into_inner().map_err(|e| io(e.into_error()))?;
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    file.write_all(&header).map_err(io)?;
    file.sync_all().map_err(io)
}
