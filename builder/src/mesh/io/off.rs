//! ASCII OFF by hand rather than with `off-rs` 2: that crate stores positions as `f32`
//! (we keep `f64`), needs the whole file as one `&str` with its own fixed count limits, and
//! does not tell a truncated file from a malformed one. Binary OFF is rejected with a clear
//! error (none of our inputs use it).
//!
//! Accepted: the header `[ST][C][N][4][n]OFF` (only 3-D), counts on the header line or the
//! next line, `#` comments, blank lines, extra per-vertex values (normals, colours, texture
//! coordinates) and per-face colours, all of which are ignored. Polygons are fan-triangulated.

use super::{MeshError, RawMesh, Source};
use crate::budget::MemoryBudget;
use nalgebra::Point3;

/// Fewest bytes a vertex line can take (`"0 0 0\n"`), to bound the claimed vertex count.
const MIN_VERTEX_BYTES: u64 = 6;
/// Fewest bytes a face line can take (`"1 0\n"`), to bound the claimed face count.
const MIN_FACE_BYTES: u64 = 4;

pub(super) fn parse(
    bytes: &[u8],
    src: Source,
    budget: &MemoryBudget,
) -> Result<RawMesh, MeshError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| src.malformed(format!("not UTF-8 text (binary data?): {e}")))?;
    // Some exporters start with a byte-order mark (the CGAL elephant does).
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);

    // Non-empty lines with comments stripped, numbered from 1 for messages.
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        let l = l.split('#').next().unwrap_or("").trim();
        (!l.is_empty()).then_some((i + 1, l))
    });

    let (_, header) = lines
        .next()
        .ok_or_else(|| src.truncated("no header line".to_string()))?;
    let mut tokens = header.split_whitespace();
    let keyword = tokens.next().unwrap_or("");
    let Some(prefix) = keyword.strip_suffix("OFF") else {
        return Err(src.malformed(format!("first line {keyword:?} is not an OFF header")));
    };
    if prefix.contains('4') || prefix.contains('n') {
        return Err(src.malformed(format!("{keyword} (non-3-D OFF) is not supported")));
    }
    if !prefix.chars().all(|c| matches!(c, 'S' | 'T' | 'C' | 'N')) {
        return Err(src.malformed(format!("unknown OFF header {keyword:?}")));
    }
    let mut rest: Vec<&str> = tokens.collect();
    if rest.first() == Some(&"BINARY") {
        return Err(src.malformed("binary OFF is not supported".to_string()));
    }
    if rest.is_empty() {
        let (_, counts) = lines
            .next()
            .ok_or_else(|| src.truncated("no vertex/face count line".to_string()))?;
        rest = counts.split_whitespace().collect();
    }
    let count = |i: usize, what: &str| -> Result<u64, MeshError> {
        let tok = rest
            .get(i)
            .ok_or_else(|| src.malformed(format!("count line lacks the {what} count")))?;
        tok.parse::<u64>().map_err(|_| {
            src.malformed(format!(
                "{what} count {tok:?} is not a non-negative integer"
            ))
        })
    };
    let nv = count(0, "vertex")?;
    let nf = count(1, "face")?;

    let len = bytes.len() as u64;
    let absurd = |what, claimed, max| src.absurd_count(what, claimed, bytes.len(), max);
    if nv > len / MIN_VERTEX_BYTES || nv > u32::MAX as u64 {
        return Err(absurd("vertices", nv, len / MIN_VERTEX_BYTES));
    }
    let left = len - nv * MIN_VERTEX_BYTES;
    if nf > left / MIN_FACE_BYTES {
        return Err(absurd("faces", nf, left / MIN_FACE_BYTES));
    }
    // The header's counts, before they size anything (a face is at least one triangle).
    budget
        .check(
            crate::budget::Site::MeshFile,
            super::raw_bytes(nv, nf),
            || format!("the OFF header claims {nv} vertices and {nf} faces"),
        )
        .map_err(|e| super::budget_error(src.file, e))?;
    let (nv, nf) = (nv as usize, nf as usize);

    let mut raw = RawMesh {
        positions: Vec::with_capacity(nv),
        triangles: Vec::with_capacity(nf),
        warnings: Vec::new(),
    };
    for v in 0..nv {
        let (line_no, line) = lines
            .next()
            .ok_or_else(|| src.truncated(format!("expected {nv} vertices, found {v}")))?;
        let mut xyz = [0.0f64; 3];
        let mut toks = line.split_whitespace();
        for c in &mut xyz {
            let tok = toks.next().ok_or_else(|| {
                src.malformed(format!(
                    "line {line_no}: vertex {v} has fewer than 3 coordinates"
                ))
            })?;
            *c = tok.parse::<f64>().map_err(|_| {
                src.malformed(format!(
                    "line {line_no}: vertex {v} coordinate {tok:?} is not a number"
                ))
            })?;
        }
        raw.positions.push(Point3::new(xyz[0], xyz[1], xyz[2]));
    }

    let mut short_faces = 0usize;
    let mut polygon: Vec<u32> = Vec::new();
    for f in 0..nf {
        let (line_no, line) = lines
            .next()
            .ok_or_else(|| src.truncated(format!("expected {nf} faces, found {f}")))?;
        let mut toks = line.split_whitespace();
        let n_tok = toks.next().unwrap_or("");
        let n: usize = n_tok.parse().map_err(|_| {
            src.malformed(format!(
                "line {line_no}: face {f} corner count {n_tok:?} is not an integer"
            ))
        })?;
        polygon.clear();
        for k in 0..n {
            let tok = toks.next().ok_or_else(|| {
                src.malformed(format!(
                    "line {line_no}: face {f} lists {k} of its {n} corners"
                ))
            })?;
            let index: i64 = tok.parse().map_err(|_| {
                src.malformed(format!(
                    "line {line_no}: face {f} index {tok:?} is not an integer"
                ))
            })?;
            polygon.push(super::index_u32(index, f, nv, src.file)?);
        }
        if !super::push_fan(&polygon, &mut raw.triangles) {
            short_faces += 1;
        }
    }
    super::warn_short_faces(&mut raw, short_faces);
    Ok(raw)
}
