//! STL through `stl_io`, ascii or binary.
//!
//! The kind is decided here rather than by `stl_io`'s probe (which takes any file starting
//! with `"solid "` for ascii): a file whose size is exactly `84 + 50·n` for the triangle count
//! `n` in its header is binary even if its 80-byte header starts with `solid`. A binary
//! header claiming more triangles than the file holds is an error before anything is read.

use std::io::Cursor;

use nalgebra::Point3;

use super::{MeshError, RawMesh, Source};

const HEADER: usize = 80;
const TRIANGLE: u64 = 50;

pub(super) fn parse(bytes: &[u8], src: Source) -> Result<RawMesh, MeshError> {
    let len = bytes.len() as u64;
    let claimed = bytes
        .get(HEADER..HEADER + 4)
        .and_then(|b| <[u8; 4]>::try_from(b).ok())
        .map(|b| u64::from(u32::from_le_bytes(b)));
    let looks_ascii = {
        let start = bytes
            .iter()
            .position(|b| !b.is_ascii_whitespace())
            .unwrap_or(0);
        bytes.get(start..start + 5) == Some(b"solid")
    };
    let exact_binary = claimed.is_some_and(|n| len == 84 + TRIANGLE * n);
    let mut warnings = Vec::new();

    let mut data: Vec<u8>;
    if exact_binary || (!looks_ascii && claimed.is_some()) {
        let n = claimed.unwrap_or(0);
        let need = 84 + TRIANGLE * n;
        if need > len {
            let max = len.saturating_sub(84) / TRIANGLE;
            return Err(src.absurd_count("triangles", n, bytes.len(), max));
        }
        if need < len {
            warnings.push(format!(
                "{} bytes after the last binary STL triangle ignored",
                len - need
            ));
        }
        // Blank the header's first bytes so `stl_io` cannot mistake it for ascii.
        data = bytes.get(..need as usize).unwrap_or(bytes).to_vec();
        for b in data.iter_mut().take(5) {
            *b = b' ';
        }
    } else if looks_ascii {
        let text = std::str::from_utf8(bytes)
            .map_err(|e| src.malformed(format!("starts with \"solid\" but is not text: {e}")))?;
        let body = text.trim_start();
        // `stl_io` wants "solid <name>"; give it a name when the file has none.
        let after = body.get(5..).unwrap_or("");
        data = if after.starts_with(' ') {
            body.as_bytes().to_vec()
        } else {
            format!("solid mesh{after}").into_bytes()
        };
    } else {
        return Err(src.truncated(format!(
            "{len} bytes: neither ascii (\"solid ...\") nor a binary header"
        )));
    }

    let mesh = stl_io::read_stl(&mut Cursor::new(&mut data)).map_err(|e| {
        // A short read is reported with the reader's words alone, anything else under its name.
        let reason = if e.kind() == std::io::ErrorKind::UnexpectedEof {
            e.to_string()
        } else {
            format!("stl_io: {e}")
        };
        src.of_reader(e.kind(), reason)
    })?;
    let nv = mesh.vertices.len();
    let mut raw = RawMesh {
        positions: mesh
            .vertices
            .iter()
            .map(|v| Point3::new(f64::from(v.0[0]), f64::from(v.0[1]), f64::from(v.0[2])))
            .collect(),
        triangles: Vec::with_capacity(mesh.faces.len()),
        warnings,
    };
    for (f, face) in mesh.faces.iter().enumerate() {
        let mut t = [0u32; 3];
        for (o, &i) in t.iter_mut().zip(&face.vertices) {
            *o = super::index_u32(i64::try_from(i).unwrap_or(-1), f, nv, src.file)?;
        }
        raw.triangles.push(t);
    }
    Ok(raw)
}
