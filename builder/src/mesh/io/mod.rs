//! Object mesh input: OBJ, OFF, PLY (ascii, binary little and big endian) and STL (ascii and
//! binary), parsed into a raw triangle soup and then cleaned up into a [`SurfaceMesh`] by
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

use std::path::Path;

use nalgebra::Point3;

use super::SurfaceMesh;

/// Largest mesh file accepted (1 GiB): far above any object a hand can grasp, and a clear
/// error instead of an out-of-memory abort for a mistaken path.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// The file formats understood by [`load_mesh`] and [`load_mesh_bytes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// Wavefront OBJ (via `tobj`); polygons are fan-triangulated, UV seams are welded.
    Obj,
    /// Object File Format, ascii (`OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`; hand parser).
    Off,
    /// Stanford PLY, ascii or binary of either endianness (via `ply-rs-bw`).
    Ply,
    /// STL, ascii or binary (via `stl_io`).
    Stl,
}

impl MeshFormat {
    /// The format for a file extension, case-insensitive (`"OBJ"`, `"ply"`, ...).
    pub fn from_extension(ext: &str) -> Option<MeshFormat> {
        match ext.to_ascii_lowercase().as_str() {
            "obj" => Some(MeshFormat::Obj),
            "off" => Some(MeshFormat::Off),
            "ply" => Some(MeshFormat::Ply),
            "stl" => Some(MeshFormat::Stl),
            _ => None,
        }
    }

    /// The format of `path`, from its extension.
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        MeshFormat::from_extension(path.extension()?.to_str()?)
    }

    /// Upper-case name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Off => "OFF",
            MeshFormat::Ply => "PLY",
            MeshFormat::Stl => "STL",
        }
    }
}

impl std::fmt::Display for MeshFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A cleaned mesh and what the clean-up found and did.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMesh {
    /// The welded, consistently oriented mesh with area-weighted normals.
    pub mesh: SurfaceMesh,
    /// Counts and warnings from parsing and clean-up.
    pub report: MeshReport,
}

/// What clean-up found in, and did to, one input mesh.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MeshReport {
    /// Vertices as stored in the file (for STL: distinct positions as `stl_io` indexes them).
    pub input_vertices: usize,
    /// Triangles after triangulating the file's polygons.
    pub input_faces: usize,
    /// Vertices removed by welding coincident positions (exact, then within tolerance).
    pub welded_vertices: usize,
    /// Faces dropped because they repeat an index or have zero area.
    pub dropped_degenerate: usize,
    /// Faces whose winding the clean-up reversed relative to the file.
    pub flipped_faces: usize,
    /// Connected components (faces connected through shared edges).
    pub components: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Edges used by more than two faces.
    pub non_manifold_edges: usize,
    /// Every edge is shared by exactly two faces and the winding is consistent.
    pub closed: bool,
    /// Human-readable notes on anything unusual (open, non-manifold, several parts, ...).
    pub warnings: Vec<String>,
}

/// Why a mesh could not be loaded. Every message starts with the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The extension is not one of obj, off, ply, stl.
    #[error("{file}: unknown mesh extension {extension:?} (expected obj, off, ply or stl)")]
    UnknownExtension { file: String, extension: String },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("{file}: file of {bytes} bytes exceeds the {limit}-byte limit")]
    TooLarge {
        file: String,
        bytes: u64,
        limit: u64,
    },
    /// No vertices or no faces.
    #[error("{file}: empty mesh: {reason}")]
    Empty { file: String, reason: String },
    /// The data ends before what the header or syntax promised.
    #[error("{file}: truncated {format} file: {reason}")]
    Truncated {
        file: String,
        format: MeshFormat,
        reason: String,
    },
    /// Malformed content (bad header, unparsable number, binary garbage, ...).
    #[error("{file}: malformed {format} file: {reason}")]
    Malformed {
        file: String,
        format: MeshFormat,
        reason: String,
    },
    /// A header claims more elements than the file's size can possibly hold.
    #[error(
        "{file}: {format} header claims {claimed} {what}, but the {bytes}-byte file can hold at most {max}"
    )]
    AbsurdCount {
        file: String,
        format: MeshFormat,
        what: &'static str,
        claimed: u64,
        bytes: usize,
        max: u64,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("{file}: vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFinite {
        file: String,
        vertex: usize,
        x: f64,
        y: f64,
        z: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("{file}: vertex index out of range: {detail}")]
    IndexOutOfRange { file: String, detail: String },
    /// Every face was degenerate (repeated index or zero area) after welding.
    #[error("{file}: all {faces} faces are degenerate (zero area or repeated vertex)")]
    AllDegenerate { file: String, faces: usize },
}

/// A mesh as parsed, before clean-up: positions and triangles (polygons already
/// fan-triangulated). Indices are not yet validated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    pub positions: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    /// Parser notes passed on to [`MeshReport::warnings`].
    pub warnings: Vec<String>,
}

/// Loads and cleans the mesh at `path`, choosing the parser by the extension
/// (case-insensitive).
pub fn load_mesh(path: &Path) -> Result<LoadedMesh, MeshError> {
    let file = path.display().to_string();
    let format = format_of(path)?;
    let io_err = |source| MeshError::Io {
        file: file.clone(),
        source,
    };
    let bytes = std::fs::metadata(path).map_err(io_err)?.len();
    if bytes > MAX_FILE_BYTES {
        return Err(MeshError::TooLarge {
            file,
            bytes,
            limit: MAX_FILE_BYTES,
        });
    }
    let data = std::fs::read(path).map_err(io_err)?;
    load_mesh_bytes(&data, format, &file)
}

/// The format of `path` by its extension, or the error naming the file.
pub fn format_of(path: &Path) -> Result<MeshFormat, MeshError> {
    MeshFormat::from_path(path).ok_or_else(|| MeshError::UnknownExtension {
        file: path.display().to_string(),
        extension: path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default(),
    })
}

/// Parses `bytes` as `format` and cleans the result; `origin` names the input in errors and
/// warnings (usually the file path).
pub fn load_mesh_bytes(
    bytes: &[u8],
    format: MeshFormat,
    origin: &str,
) -> Result<LoadedMesh, MeshError> {
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(MeshError::TooLarge {
            file: origin.to_string(),
            bytes: bytes.len() as u64,
            limit: MAX_FILE_BYTES,
        });
    }
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(MeshError::Empty {
            file: origin.to_string(),
            reason: "the file holds no data".to_string(),
        });
    }
    let raw = parse_raw(bytes, format, origin)?;
    super::cleanup::clean(raw, origin)
}

/// Parses `bytes` into a [`RawMesh`] without cleaning it up.
pub fn parse_raw(bytes: &[u8], format: MeshFormat, origin: &str) -> Result<RawMesh, MeshError> {
    match format {
        MeshFormat::Obj => obj::parse(bytes, origin),
        MeshFormat::Off => off::parse(bytes, origin),
        MeshFormat::Ply => ply::parse(bytes, origin),
        MeshFormat::Stl => stl::parse(bytes, origin),
    }
}

/// Converts a file index to `u32`, or reports it out of range.
fn index_u32(index: i64, face: usize, vertices: usize, origin: &str) -> Result<u32, MeshError> {
    if index >= 0 && (index as u64) < vertices as u64 && index <= u32::MAX as i64 {
        Ok(index as u32)
    } else {
        Err(MeshError::IndexOutOfRange {
            file: origin.to_string(),
            detail: format!(
                "face {face} refers to vertex {index}, but there are {vertices} vertices"
            ),
        })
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
