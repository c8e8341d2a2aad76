//! Object mesh input: OBJ, OFF, PLY (ascii, binary little and big endian) and STL (ascii and
//! binary), parsed into a raw triangle soup and then cleaned up into a [`SurfaceMesh`](crate::mesh::SurfaceMesh) by
//! [`crate::mesh::cleanup::clean`] (design.md, pipeline step 3).
//!
//! Every failure is a [`MeshError`] whose message starts with the file it concerns. No input
//! can make a parser panic or allocate beyond a small multiple of the input size: counts
//! claimed by headers are checked against the bytes that are actually there before anything
//! is reserved.

mod obj;
mod off;
mod ply;
mod stl;

use crate::budget::{MemoryBudget, Site};
use std::path::Path;

pub use super::cleanup::{LoadedMesh, MeshReport};
pub use super::raw::{MeshError, MeshErrorKind, MeshFormat, RawMesh};

/// Largest mesh file accepted (1 GiB): far above any object a hand can grasp, and a clear
/// error instead of an out-of-memory abort for a mistaken path.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Loads and cleans the mesh at `path`, choosing the parser by the extension
/// (case-insensitive), within the default [`MemoryBudget`].
pub fn load_mesh(path: &Path) -> Result<LoadedMesh, MeshError> {
    load_mesh_within(path, &MemoryBudget::default())
}

/// [`load_mesh`] within `budget`: the parse (from the header's counts, where the format has
/// a header) and the clean-up (from the parsed counts) are estimated before they allocate.
pub fn load_mesh_within(path: &Path, budget: &MemoryBudget) -> Result<LoadedMesh, MeshError> {
    let file = path.display().to_string();
    let format = format_of(path)?;
    let io_err = |source| MeshError::new(file.clone(), MeshErrorKind::Io { source });
    let bytes = std::fs::metadata(path).map_err(io_err)?.len();
    if bytes > MAX_FILE_BYTES {
        return Err(MeshError::new(
            file,
            MeshErrorKind::TooLarge {
                bytes,
                limit: MAX_FILE_BYTES,
            },
        ));
    }
    let data = std::fs::read(path).map_err(io_err)?;
    load_mesh_bytes_within(&data, format, &file, budget)
}

/// The format of `path` by its extension, or the error naming the file.
pub fn format_of(path: &Path) -> Result<MeshFormat, MeshError> {
    MeshFormat::from_path(path).ok_or_else(|| {
        MeshError::new(
            path.display().to_string(),
            MeshErrorKind::UnknownExtension {
                extension: path
                    .extension()
                    .map(|e| e.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            },
        )
    })
}

/// Parses `bytes` as `format` and cleans the result; `origin` names the input in errors and
/// warnings (usually the file path). Within the default [`MemoryBudget`].
pub fn load_mesh_bytes(
    bytes: &[u8],
    format: MeshFormat,
    origin: &str,
) -> Result<LoadedMesh, MeshError> {
    load_mesh_bytes_within(bytes, format, origin, &MemoryBudget::default())
}

/// [`load_mesh_bytes`] within `budget` (see [`load_mesh_within`]).
pub fn load_mesh_bytes_within(
    bytes: &[u8],
    format: MeshFormat,
    origin: &str,
    budget: &MemoryBudget,
) -> Result<LoadedMesh, MeshError> {
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(MeshError::new(
            origin.to_string(),
            MeshErrorKind::TooLarge {
                bytes: bytes.len() as u64,
                limit: MAX_FILE_BYTES,
            },
        ));
    }
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(MeshError::new(
            origin.to_string(),
            MeshErrorKind::Empty {
                reason: "the file holds no data".to_string(),
            },
        ));
    }
    let raw = parse_raw_within(bytes, format, origin, budget)?;
    let (nv, nt) = (raw.positions.len(), raw.triangles.len());
    budget
        .check(
            Site::MeshCleanup,
            super::cleanup::clean_bytes(nv, nt),
            || format!("{nv} vertices, {nt} triangles"),
        )
        .map_err(|source| budget_error(origin, source))?;
    super::cleanup::clean(raw, origin)
}

/// Parses `bytes` into a [`RawMesh`] without cleaning it up (default budget).
pub fn parse_raw(bytes: &[u8], format: MeshFormat, origin: &str) -> Result<RawMesh, MeshError> {
    parse_raw_within(bytes, format, origin, &MemoryBudget::default())
}

/// [`parse_raw`] within `budget`: OFF and PLY check their header's counts against it before
/// reserving; OBJ and STL have no counts up front, and their parsers' memory is bounded by the
/// input's size (the clean-up check then sees the parsed counts).
pub fn parse_raw_within(
    bytes: &[u8],
    format: MeshFormat,
    origin: &str,
    budget: &MemoryBudget,
) -> Result<RawMesh, MeshError> {
    let src = Source {
        file: origin,
        format,
    };
    match format {
        MeshFormat::Obj => obj::parse(bytes, src),
        MeshFormat::Off => off::parse(bytes, src, budget),
        MeshFormat::Ply => ply::parse(bytes, src, budget),
        MeshFormat::Stl => stl::parse(bytes, src),
    }
}

/// The file a parser reads and the format it reads it as, which every error about the
/// file's content names: the parsers' errors are built here so that every format words them
/// alike.
#[derive(Debug, Clone, Copy)]
struct Source<'a> {
    file: &'a str,
    format: MeshFormat,
}

impl Source<'_> {
    /// An error of this file.
    fn error(self, kind: MeshErrorKind) -> MeshError {
        MeshError::new(self.file, kind)
    }

    /// [`MeshErrorKind::Malformed`]: the file says something it may not.
    fn malformed(self, reason: String) -> MeshError {
        self.error(MeshErrorKind::Malformed {
            format: self.format,
            reason,
        })
    }

    /// [`MeshErrorKind::Truncated`]: the file ends too soon.
    fn truncated(self, reason: String) -> MeshError {
        self.error(MeshErrorKind::Truncated {
            format: self.format,
            reason,
        })
    }

    /// A reader library's error: truncated when the data ran out (`UnexpectedEof`),
    /// malformed otherwise.
    fn of_reader(self, kind: std::io::ErrorKind, reason: String) -> MeshError {
        if kind == std::io::ErrorKind::UnexpectedEof {
            self.truncated(reason)
        } else {
            self.malformed(reason)
        }
    }

    /// [`MeshErrorKind::AbsurdCount`]: the header claims `claimed` `what`, but the `bytes`-byte
    /// file can hold at most `max`.
    fn absurd_count(self, what: &'static str, claimed: u64, bytes: usize, max: u64) -> MeshError {
        self.error(MeshErrorKind::AbsurdCount {
            format: self.format,
            what,
            claimed,
            bytes,
            max,
        })
    }
}

/// The [`MeshError`] of an input over the budget.
fn budget_error(origin: &str, source: crate::budget::BudgetError) -> MeshError {
    MeshError::new(origin.to_string(), MeshErrorKind::Budget { source })
}

/// Bytes of a raw mesh of `vertices` positions and `triangles` faces.
fn raw_bytes(vertices: u64, triangles: u64) -> u64 {
    let v = std::mem::size_of::<nalgebra::Point3<f64>>() as u64;
    let t = std::mem::size_of::<[u32; 3]>() as u64;
    vertices
        .saturating_mul(v)
        .saturating_add(triangles.saturating_mul(t))
}

/// Converts a file index to `u32`, or reports it out of range.
fn index_u32(index: i64, face: usize, vertices: usize, origin: &str) -> Result<u32, MeshError> {
    if index >= 0 && (index as u64) < vertices as u64 && index <= u32::MAX as i64 {
        Ok(index as u32)
    } else {
        Err(MeshError::new(
            origin.to_string(),
            MeshErrorKind::IndexOutOfRange {
                detail: format!(
                    "face {face} refers to vertex {index}, but there are {vertices} vertices"
                ),
            },
        ))
    }
}

/// The one warning for faces that [`push_fan`] skipped.
fn warn_short_faces(raw: &mut RawMesh, short_faces: usize) {
    if short_faces > 0 {
        raw.warnings.push(format!(
            "{short_faces} faces with fewer than 3 corners skipped"
        ));
    }
}

/// Fan-triangulates one polygon (already validated indices) into `out`. Polygons with fewer
/// than three corners yield nothing and return `false`.
fn push_fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) -> bool {
    let Some((&first, rest)) = polygon.split_first() else {
        return false;
    };
    if rest.len() < 2 {
        return false;
    }
    for pair in rest.windows(2) {
        out.push([first, pair[0], pair[1]]);
    }
    true
}
