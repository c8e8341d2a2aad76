//! Generations and the `CURRENT` pointer.
//!
//! A store directory holds one sled database per generation, `gen-<N>/`, and a pointer file
//! `CURRENT` naming the last complete one:
//!
//! ```text
//! generation 7
//! schema 1
//! ```
//!
//! A generation becomes visible only when `CURRENT` is switched to it, atomically: the new
//! pointer is written to `CURRENT.tmp`, fsynced, renamed over `CURRENT`, and the directory is
//! fsynced so the rename itself is durable. A reader therefore sees either the old or the new
//! pointer, never a torn one, and never a generation that was still being written. Directories
//! of generations newer than `CURRENT` are leftovers of killed builds; the next writer removes
//! them. `WRITER.lock` (an advisory file lock) keeps writers one at a time.

use crate::StoreError;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the pointer file.
pub const CURRENT: &str = "CURRENT";
const CURRENT_TMP: &str = "CURRENT.tmp";
/// Name of the writers' lock file.
pub const WRITER_LOCK: &str = "WRITER.lock";

/// The pointer's contents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pointer {
    pub generation: u64,
    pub schema: u32,
}

/// `dir/gen-<n>`.
pub fn generation_dir(dir: &Path, n: u64) -> PathBuf {
    dir.join(format!("gen-{n}"))
}

/// Reads `CURRENT`. `Ok(None)` when the directory exists but no generation was completed;
/// [`StoreError::NotFound`] when the directory does not exist.
pub fn read_pointer(dir: &Path) -> Result<Option<Pointer>, StoreError> {
    if !dir.is_dir() {
        return Err(StoreError::NotFound {
            path: dir.to_path_buf(),
        });
    }
    let path = dir.join(CURRENT);
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(StoreError::io(&path, e)),
    };
    parse_pointer(&text)
        .map(Some)
        .map_err(|reason| StoreError::BadPointer { path, reason })
}

fn parse_pointer(text: &str) -> Result<Pointer, String> {
    let mut generation = None;
    let mut schema = None;
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("generation"), Some(n), None) => {
                generation = Some(
                    n.parse::<u64>()
                        .map_err(|e| format!("generation {n:?}: {e}"))?,
                )
            }
            (Some("schema"), Some(n), None) => {
                schema = Some(n.parse::<u32>().map_err(|e| format!("schema {n:?}: {e}"))?)
            }
            (None, _, _) => {}
            _ => return Err(format!("unexpected line {line:?}")),
        }
    }
    match (generation, schema) {
        (Some(generation), Some(schema)) => Ok(Pointer { generation, schema }),
        _ => Err("missing `generation` or `schema` line".to_string()),
    }
}

fn fsync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| StoreError::io(dir, e))
}

/// Switches `CURRENT` to `pointer` atomically and durably (write temp, fsync, rename, fsync dir).
pub fn write_pointer(dir: &Path, pointer: Pointer) -> Result<(), StoreError> {
    let tmp = dir.join(CURRENT_TMP);
    {
        let mut f = File::create(&tmp).map_err(|e| StoreError::io(&tmp, e))?;
        write!(
            f,
            "generation {}\nschema {}\n",
            pointer.generation, pointer.schema
        )
        .and_then(|_| f.sync_all())
        .map_err(|e| StoreError::io(&tmp, e))?;
    }
    let cur = dir.join(CURRENT);
    fs::rename(&tmp, &cur).map_err(|e| StoreError::io(&cur, e))?;
    fsync_dir(dir)
}

/// Numbers of every `gen-<N>` directory in `dir`, ascending.
pub fn list_generations(dir: &Path) -> Result<Vec<u64>, StoreError> {
    let mut out = Vec::new();
    for entry in fs::read_dir(dir).map_err(|e| StoreError::io(dir, e))? {
        let entry = entry.map_err(|e| StoreError::io(dir, e))?;
        let name = entry.file_name();
        if let Some(n) = name
            .to_str()
            .and_then(|s| s.strip_prefix("gen-"))
            .and_then(|s| s.parse::<u64>().ok())
        {
            out.push(n);
        }
    }
    out.sort_unstable();
    Ok(out)
}

/// Removes generations other than the `keep` newest at or below `current`, and every
/// generation above `current` (an unfinished build's). Call only while holding the writer lock.
/// Returns the generations removed.
pub fn prune(dir: &Path, current: u64, keep: usize) -> Result<Vec<u64>, StoreError> {
    let gens = list_generations(dir)?;
    let kept: Vec<u64> = gens
        .iter()
        .copied()
        .filter(|&g| g <= current)
        .rev()
        .take(keep.max(1))
        .collect();
    let mut removed = Vec::new();
    for g in gens {
        if !kept.contains(&g) {
            let p = generation_dir(dir, g);
            fs::remove_dir_all(&p).map_err(|e| StoreError::io(&p, e))?;
            removed.push(g);
        }
    }
    Ok(removed)
}

/// Removes generation directories above `current`: leftovers of builds killed before they
/// switched the pointer. Call only while holding the writer lock.
pub fn remove_unfinished(dir: &Path, current: Option<u64>) -> Result<Vec<u64>, StoreError> {
    let mut removed = Vec::new();
    for g in list_generations(dir)? {
        if current.is_none_or(|c| g > c) {
            let p = generation_dir(dir, g);
            fs::remove_dir_all(&p).map_err(|e| StoreError::io(&p, e))?;
            removed.push(g);
        }
    }
    Ok(removed)
}

/// The writers' exclusive lock on a store directory, released on drop.
#[derive(Debug)]
pub struct WriterLock {
    _file: File,
}

impl WriterLock {
    /// Takes the lock, or fails with [`StoreError::Busy`] when another writer holds it.
    pub fn acquire(dir: &Path) -> Result<WriterLock, StoreError> {
        let path = dir.join(WRITER_LOCK);
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| StoreError::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => Ok(WriterLock { _file: file }),
            Err(fs::TryLockError::WouldBlock) => Err(StoreError::Busy {
                path: dir.to_path_buf(),
                lock: path,
            }),
            Err(fs::TryLockError::Error(e)) => Err(StoreError::io(&path, e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pointer_parses_strictly() {
        assert_eq!(
            parse_pointer("generation 3\nschema 1\n"),
            Ok(Pointer {
                generation: 3,
                schema: 1
            })
        );
        assert!(parse_pointer("generation 3\n").is_err());
        assert!(parse_pointer("generation x\nschema 1\n").is_err());
        assert!(parse_pointer("gen").is_err());
        assert!(parse_pointer("").is_err());
    }
}
