//! Generations and the `CURRENT` pointer.
//!
//! A store directory holds one immutable file per published generation,
//! `generations/gen-<N>.gdb` ([`crate::gen_file`]), a pointer file `CURRENT` naming the one
//! readers serve, the builder's working sled database `work/` while a build runs, and
//! `WRITER.lock`:
//!
//! ```text
//! generation 7
//! schema 1
//! store 2f0c…-…
//! ```
//!
//! A generation becomes visible only when `CURRENT` is switched to it, atomically, after its
//! file was written, fsynced, renamed into place and verified: the new pointer is written to
//! `CURRENT.tmp`, fsynced, renamed over `CURRENT`, and the directory is fsynced so the rename
//! itself is durable. A reader therefore sees either the old or the new pointer, never a torn
//! one, and never a generation that was still being written. Generation files newer than
//! `CURRENT` are leftovers of builds that failed between the two renames; the next writer
//! removes them. `WRITER.lock` (an advisory file lock) keeps writers one at a time.

use crate::gen_file::{self, GenFile};
use crate::identity::StoreId;
use crate::StoreError;
use graspdb_schema::SCHEMA_VERSION;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Name of the pointer file.
pub const CURRENT: &str = "CURRENT";
const CURRENT_TMP: &str = "CURRENT.tmp";
/// Name of the writers' lock file.
pub const WRITER_LOCK: &str = "WRITER.lock";
/// Name of the builder's working sled database (exists only while a build runs, or after one
/// was killed).
pub const WORK: &str = "work";

/// The pointer's contents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pointer {
    pub generation: u64,
    pub schema: u32,
    pub store_id: StoreId,
}

impl Pointer {
    /// [`StoreError::SchemaVersion`] when the pointer names a schema other than this build's:
    /// readers and writers refuse such a store before touching its generations.
    pub fn check_schema(&self, dir: &Path) -> Result<(), StoreError> {
        if self.schema != SCHEMA_VERSION {
            return Err(StoreError::SchemaVersion {
                path: dir.to_path_buf(),
                found: self.schema,
                expected: SCHEMA_VERSION,
            });
        }
        Ok(())
    }
}

/// [`StoreError::NotADirectory`] when `dir` exists and is not a directory (a missing one is for
/// the caller to create or refuse).
pub fn store_dir(dir: &Path) -> Result<(), StoreError> {
    if dir.exists() && !dir.is_dir() {
        return Err(StoreError::NotADirectory {
            path: dir.to_path_buf(),
        });
    }
    Ok(())
}

/// Reads `CURRENT`. `Ok(None)` when the directory exists but has no pointer;
/// [`StoreError::NotFound`] when the directory does not exist, [`StoreError::NotADirectory`]
/// when the path is something else; [`StoreError::BadPointer`] when the pointer does not parse.
pub fn read_pointer(dir: &Path) -> Result<Option<Pointer>, StoreError> {
    store_dir(dir)?;
    if !dir.is_dir() {
        return Err(StoreError::NotFound {
            path: dir.to_path_buf(),
        });
    }
    let path = dir.join(CURRENT);
    let text = match fs::read(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(StoreError::io(&path, e)),
    };
    let text = String::from_utf8(text).map_err(|_| StoreError::BadPointer {
        path: path.clone(),
        reason: "not UTF-8 text".to_string(),
    })?;
    parse_pointer(&text)
        .map(Some)
        .map_err(|reason| StoreError::BadPointer { path, reason })
}

fn parse_pointer(text: &str) -> Result<Pointer, String> {
    let mut generation = None;
    let mut schema = None;
    let mut store_id = None;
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
            (Some("store"), Some(id), None) => {
                store_id = Some(StoreId::parse(id).ok_or(format!("store id {id:?} is not a UUID"))?)
            }
            (None, _, _) => {}
            _ => return Err(format!("unexpected line {line:?}")),
        }
    }
    match (generation, schema, store_id) {
        (Some(generation), Some(schema), Some(store_id)) => Ok(Pointer {
            generation,
            schema,
            store_id,
        }),
        _ => Err("missing `generation`, `schema` or `store` line".to_string()),
    }
}

pub(crate) fn fsync_dir(dir: &Path) -> Result<(), StoreError> {
    File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(|e| StoreError::io(dir, e))
}

/// Switches `CURRENT` to `pointer` atomically and durably (write temp, fsync, rename, fsync dir).
pub fn write_pointer(dir: &Path, pointer: Pointer) -> Result<(), StoreError> {
    let tmp = dir.join(CURRENT_TMP);
    let written = File::create(&tmp)
        .and_then(|mut f| {
            write!(
                f,
                "generation {}\nschema {}\nstore {}\n",
                pointer.generation, pointer.schema, pointer.store_id
            )?;
            f.sync_all()
        })
        .map_err(|e| StoreError::io(&tmp, e));
    if let Err(e) = written {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    let cur = dir.join(CURRENT);
    fs::rename(&tmp, &cur).map_err(|e| StoreError::io(&cur, e))?;
    fsync_dir(dir)
}

/// Numbers of every generation file in `dir/generations`, ascending (none when the folder
/// does not exist).
pub fn list_generations(dir: &Path) -> Result<Vec<u64>, StoreError> {
    let gdir = gen_file::generations_dir(dir);
    let mut out = Vec::new();
    let entries = match fs::read_dir(&gdir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(StoreError::io(&gdir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| StoreError::io(&gdir, e))?;
        if let Some(n) = entry
            .file_name()
            .to_str()
            .and_then(gen_file::parse_file_name)
        {
            out.push(n);
        }
    }
    out.sort_unstable();
    Ok(out)
}

/// Whether `dir` holds generations of the earlier layout (one sled folder `gen-<N>/` each).
pub fn has_old_layout(dir: &Path) -> bool {
    fs::read_dir(dir).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            e.file_name()
                .to_str()
                .and_then(|s| s.strip_prefix("gen-"))
                .is_some_and(|n| n.parse::<u64>().is_ok())
                && e.path().is_dir()
        })
    })
}

fn remove(dir: &Path, g: u64) -> Result<(), StoreError> {
    let p = gen_file::file_path(dir, g);
    fs::remove_file(&p).map_err(|e| StoreError::io(&p, e))
}

/// After generation `current` was published and verified: keeps it and the `keep - 1` newest
/// intact generations below it, removes every other generation file. An intact generation is
/// only ever removed once a newer verified one is published. Call only while holding the
/// writer lock. Returns the generations removed.
pub fn prune(dir: &Path, current: u64, keep: usize) -> Result<Vec<u64>, StoreError> {
    let mut kept = 1;
    let mut removed = Vec::new();
    for g in list_generations(dir)?.into_iter().rev() {
        if g == current {
            continue;
        }
        let intact =
            g < current && GenFile::read(&gen_file::file_path(dir, g)).is_ok_and(|f| f.intact());
        if intact && kept < keep.max(1) {
            kept += 1;
            continue;
        }
        remove(dir, g)?;
        removed.push(g);
    }
    if !removed.is_empty() {
        fsync_dir(&gen_file::generations_dir(dir))?;
    }
    Ok(removed)
}

/// Removes what killed or failed builds left: generation files above `current` (written but
/// never published), `*.tmp` files and the working sled database. With no valid `current`,
/// no generation file is removed. Call only while holding the writer lock.
pub fn remove_unfinished(dir: &Path, current: Option<u64>) -> Result<Vec<u64>, StoreError> {
    let mut removed = Vec::new();
    if let Some(c) = current {
        for g in list_generations(dir)? {
            if g > c {
                remove(dir, g)?;
                removed.push(g);
            }
        }
    }
    let gdir = gen_file::generations_dir(dir);
    if let Ok(entries) = fs::read_dir(&gdir) {
        for e in entries.flatten() {
            if e.file_name().to_str().is_some_and(|n| n.ends_with(".tmp")) {
                fs::remove_file(e.path()).map_err(|err| StoreError::io(e.path(), err))?;
            }
        }
    }
    let _ = fs::remove_file(dir.join(CURRENT_TMP));
    let work = dir.join(WORK);
    if work.exists() {
        fs::remove_dir_all(&work).map_err(|e| StoreError::io(&work, e))?;
    }
    Ok(removed)
}

/// `dir/work`.
pub fn work_dir(dir: &Path) -> PathBuf {
    dir.join(WORK)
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
        let id = StoreId::new_random();
        assert_eq!(
            parse_pointer(&format!("generation 3\nschema 1\nstore {id}\n")),
            Ok(Pointer {
                generation: 3,
                schema: 1,
                store_id: id,
            })
        );
        assert!(parse_pointer("generation 3\nschema 1\n").is_err());
        assert!(parse_pointer("generation 3\n").is_err());
        assert!(parse_pointer("generation x\nschema 1\n").is_err());
        assert!(parse_pointer("gen").is_err());
        assert!(parse_pointer("").is_err());
    }
}
