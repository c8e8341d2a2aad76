//! Stanford PLY through `ply-rs-bw`: ascii, binary little endian and binary big endian.
//!
//! The header is read first and every element count is checked against the bytes left in
//! the file (each element needs at least one byte per ascii value, or its fixed binary
//! size) before any payload is read. Positions come from the `vertex` element's `x`, `y`,
//! `z` (any numeric type), faces from the `face` element's `vertex_indices` (or
//! `vertex_index`) list; other elements and properties are read and ignored.

use std::io::Cursor;

use nalgebra::Point3;
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    Encoding, Header, Property, PropertyAccess, PropertyAccessResult, PropertyType, ScalarType,
};

use super::{MeshError, RawMesh, Source};
use crate::budget::MemoryBudget;

/// One `vertex` element: the coordinates found, and which were present.
struct PlyVertex {
    xyz: [f64; 3],
}

impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        PlyVertex { xyz: [f64::NAN; 3] }
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        let slot = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return PropertyAccessResult::Ignored,
        };
        match scalar_f64(&property) {
            Some(v) => {
                self.xyz[slot] = v;
                PropertyAccessResult::Set
            }
            None => PropertyAccessResult::UnsupportedType,
        }
    }
}

/// One `face` element: its corner indices (widened to `i64` so negatives are caught).
struct PlyFace {
    corners: Vec<i64>,
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        PlyFace {
            corners: Vec::new(),
        }
    }
    fn set_property(&mut self, name: &str, property: Property) -> PropertyAccessResult {
        if name != "vertex_indices" && name != "vertex_index" {
            return PropertyAccessResult::Ignored;
        }
        self.corners = match property {
            Property::ListChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUChar(v) => v.into_iter().map(i64::from).collect(),
            Property::ListShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUShort(v) => v.into_iter().map(i64::from).collect(),
            Property::ListInt(v) => v.into_iter().map(i64::from).collect(),
            Property::ListUInt(v) => v.into_iter().map(i64::from).collect(),
            _ => return PropertyAccessResult::UnsupportedType,
        };
        PropertyAccessResult::Set
    }
}

/// An element we do not use.
struct Skip;

impl PropertyAccess for Skip {
    fn new() -> Self {
        Skip
    }
}

fn scalar_f64(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => f64::from(v),
        Property::UChar(v) => f64::from(v),
        Property::Short(v) => f64::from(v),
        Property::UShort(v) => f64::from(v),
        Property::Int(v) => f64::from(v),
        Property::UInt(v) => f64::from(v),
        Property::Float(v) => f64::from(v),
        Property::Double(v) => v,
        _ => return None,
    })
}

fn scalar_size(t: &ScalarType) -> u64 {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// Fewest payload bytes one element of `properties` can occupy (at least 1, so that an
/// element with no properties cannot claim unbounded counts).
fn min_element_bytes<'a>(
    properties: impl Iterator<Item = &'a PropertyType>,
    encoding: Encoding,
) -> u64 {
    let bytes: u64 = properties
        .map(|t| match (encoding, t) {
            // A number and a separator.
            (Encoding::Ascii, _) => 2,
            (_, PropertyType::Scalar(s)) => scalar_size(s),
            // An empty list still stores its length.
            (_, PropertyType::List(count, _)) => scalar_size(count),
        })
        .sum();
    bytes.max(1)
}

pub(super) fn parse(
    bytes: &[u8],
    src: Source,
    budget: &MemoryBudget,
) -> Result<RawMesh, MeshError> {
    let mut reader = Reader::new(Cursor::new(bytes));
    let header: Header = Parser::<Skip>::new()
        .read_header(&mut reader)
        .map_err(|e| src.malformed(format!("header: {}", one_line(&e))))?;

    // Bound every claimed count by the bytes after the header.
    let left = (bytes.len() as u64).saturating_sub(reader.get_ref().position());
    let mut need: u64 = 0;
    for (name, def) in &header.elements {
        let per = min_element_bytes(
            def.properties.values().map(|p| &p.data_type),
            header.encoding,
        );
        let max = left.saturating_sub(need) / per;
        if def.count as u64 > max {
            let what = if name == "face" {
                "faces"
            } else if name == "vertex" {
                "vertices"
            } else {
                "elements"
            };
            return Err(src.absurd_count(what, def.count as u64, bytes.len(), max));
        }
        need += def.count as u64 * per;
    }

    // The header's counts, before the payload is read: each vertex is parsed into a
    // `PlyVertex` and then a position; each face into a `PlyFace` (a corner list of at least
    // three i64 on the heap) and then at least one triangle.
    let count = |name: &str| header.elements.get(name).map_or(0, |d| d.count as u64);
    let (nv, nf) = (count("vertex"), count("face"));
    let per_vertex = std::mem::size_of::<PlyVertex>() as u64;
    let per_face = std::mem::size_of::<PlyFace>() as u64 + 3 * 8 + 16;
    budget
        .check(
            crate::budget::Site::MeshFile,
            super::raw_bytes(nv, nf)
                .saturating_add(nv.saturating_mul(per_vertex))
                .saturating_add(nf.saturating_mul(per_face)),
            || format!("the PLY header claims {nv} vertices and {nf} faces"),
        )
        .map_err(|e| super::budget_error(src.file, e))?;

    let vertex_def = header
        .elements
        .get("vertex")
        .ok_or_else(|| src.malformed("no \"vertex\" element".to_string()))?;
    for axis in ["x", "y", "z"] {
        if !vertex_def.properties.contains_key(axis) {
            return Err(src.malformed(format!("\"vertex\" element has no {axis:?} property")));
        }
    }
    if let Some(face_def) = header.elements.get("face") {
        if !face_def.properties.contains_key("vertex_indices")
            && !face_def.properties.contains_key("vertex_index")
        {
            return Err(
                src.malformed("\"face\" element has no \"vertex_indices\" list".to_string())
            );
        }
    }

    let payload_err = |what: &str, e: ply_rs_bw::parser::ParseError| {
        src.of_reader(e.kind(), format!("{what}: {}", one_line(&e)))
    };

    let mut raw = RawMesh::default();
    let mut faces: Vec<PlyFace> = Vec::new();
    for (name, def) in &header.elements {
        match name.as_str() {
            "vertex" => {
                let verts = Parser::<PlyVertex>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| payload_err("vertex data", e))?;
                raw.positions = verts
                    .into_iter()
                    .map(|v| Point3::new(v.xyz[0], v.xyz[1], v.xyz[2]))
                    .collect();
            }
            "face" => {
                faces = Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| payload_err("face data", e))?;
            }
            other => {
                Parser::<Skip>::new()
                    .read_payload_for_element(&mut reader, def, &header)
                    .map_err(|e| payload_err(&format!("{other:?} data"), e))?;
            }
        }
    }

    let nv = raw.positions.len();
    let mut short_faces = 0usize;
    let mut polygon: Vec<u32> = Vec::new();
    for (f, face) in faces.iter().enumerate() {
        polygon.clear();
        for &i in &face.corners {
            polygon.push(super::index_u32(i, f, nv, src.file)?);
        }
        if !super::push_fan(&polygon, &mut raw.triangles) {
            short_faces += 1;
        }
    }
    super::warn_short_faces(&mut raw, short_faces);
    Ok(raw)
}

/// `e` on one line: ply-rs puts its chain of causes on tab-indented lines of their own
/// ("...\n\tError: Couldn't find a list element at index 1.\n\tError: failed to fill whole
/// buffer"), which broke the one-line-per-failure output of `build` and `list`.
fn one_line(e: &dyn std::fmt::Display) -> String {
    // A quoted input line keeps its newline before the closing quote: drop it first, so that
    // the quote does not end up behind the "; ".
    e.to_string()
        .replace("\n'", "'")
        .lines()
        .map(|l| l.trim().trim_start_matches("Error: "))
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}
