//! A mesh as parsed, before clean-up, and everything that can go wrong loading one: the
//! types that the parsers (`mesh::io`) and the clean-up (`mesh::cleanup`) share, kept apart
//! so that the clean-up does not depend on the parsers.

use nalgebra::Point3;
use std::path::Path;

/// The file formats understood by [`load_mesh`](crate::mesh::io::load_mesh) and
/// [`load_mesh_bytes`](crate::mesh::io::load_mesh_bytes).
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

/// A mesh as parsed, before clean-up: positions and triangles (polygons already
/// fan-triangulated). Indices are not yet validated.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RawMesh {
    pub positions: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    /// Parser notes passed on to [`MeshReport::warnings`].
    pub warnings: Vec<String>,
}

/// Why a mesh could not be loaded: the file (every message starts with it) and what is wrong
/// with it.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {kind}")]
pub struct MeshError {
    /// The input as the caller named it (a path, or an origin such as `"<stdin>"`).
    pub file: String,
    #[source]
    pub kind: MeshErrorKind,
}

impl MeshError {
    pub fn new(file: impl Into<String>, kind: MeshErrorKind) -> MeshError {
        MeshError {
            file: file.into(),
            kind,
        }
    }
}

/// What is wrong with a mesh file ([`MeshError::kind`]).
#[derive(Debug, thiserror::Error)]
pub enum MeshErrorKind {
    /// The file could not be read.
    #[error("cannot read: {source}")]
    Io {
        #[source]
        source: std::io::Error,
    },
    /// The extension is not one of obj, off, ply, stl.
    #[error("unknown mesh extension {extension:?} (expected obj, off, ply or stl)")]
    UnknownExtension { extension: String },
    /// The file is larger than [`MAX_FILE_BYTES`](crate::mesh::io::MAX_FILE_BYTES).
    #[error("file of {bytes} bytes exceeds the {limit}-byte limit")]
    TooLarge { bytes: u64, limit: u64 },
    /// No vertices or no faces.
    #[error("empty mesh: {reason}")]
    Empty { reason: String },
    /// The data ends before what the header or syntax promised.
    #[error("truncated {format} file: {reason}")]
    Truncated { format: MeshFormat, reason: String },
    /// Malformed content (bad header, unparsable number, binary garbage, ...).
    #[error("malformed {format} file: {reason}")]
    Malformed { format: MeshFormat, reason: String },
    /// A header claims more elements than the file's size can possibly hold.
    #[error(
        "{format} header claims {claimed} {what}, but the {bytes}-byte file can hold at most {max}"
    )]
    AbsurdCount {
        format: MeshFormat,
        what: &'static str,
        claimed: u64,
        bytes: usize,
        max: u64,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFinite {
        vertex: usize,
        x: f64,
        y: f64,
        z: f64,
    },
    /// A vertex coordinate so large that areas and volumes of the mesh overflow `f64`.
    #[error(
        "vertex {vertex} has a coordinate of magnitude {magnitude:e}, beyond the {limit:e} that areas and volumes can be computed with (is the file corrupt, or in some unit far from m/mm?)"
    )]
    HugeCoordinate {
        vertex: usize,
        magnitude: f64,
        limit: f64,
    },
    /// A face refers to a vertex that does not exist.
    #[error("vertex index out of range: {detail}")]
    IndexOutOfRange { detail: String },
    /// Every face was degenerate (repeated index or zero area) after welding.
    #[error("all {faces} faces are degenerate (zero area or repeated vertex)")]
    AllDegenerate { faces: usize },
    /// Parsing or cleaning the mesh would take more memory than the budget allows (checked
    /// from the header's counts, or the parsed counts, before allocating).
    #[error("{source}")]
    Budget {
        #[source]
        source: crate::budget::BudgetError,
    },
}
