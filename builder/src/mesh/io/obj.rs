//! Wavefront OBJ through `tobj` (built with `use_f64`, so positions stay `f64`).
//!
//! Faces are read with position indices only (`single_index: false`), so vertices split at UV
//! or normal seams share one position index; groups and objects are merged into one soup and
//! their shared border vertices are welded later by position. Materials are never loaded.

use std::io::Cursor;

use nalgebra::Point3;

use super::{MeshError, MeshErrorKind, RawMesh, Source};

pub(super) fn parse(bytes: &[u8], src: Source) -> Result<RawMesh, MeshError> {
    if std::str::from_utf8(bytes).is_err() {
        return Err(src.malformed("not UTF-8 text (binary data?)".to_string()));
    }
    // The struct update covers fields that tobj's optional features (merging, reordering)
    // add if anything else in the build enables them.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mut reader = Cursor::new(bytes);
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| match e {
        tobj::LoadError::FaceVertexOutOfBounds => MeshError::new(
            src.file.to_string(),
            MeshErrorKind::IndexOutOfRange {
                detail: "a face refers to a vertex that is not defined".to_string(),
            },
        ),
        other => src.malformed(format!("tobj: {other}")),
    })?;

    let mut raw = RawMesh::default();
    for model in &models {
        let mesh = &model.mesh;
        let base = raw.positions.len();
        let points = triples(&mesh.positions, &model.name, "position array length")
            .map_err(|r| src.malformed(r))?;
        raw.positions
            .extend(points.iter().map(|&[x, y, z]| Point3::new(x, y, z)));
        let tris = triples(&mesh.indices, &model.name, "triangulated index count")
            .map_err(|r| src.malformed(r))?;
        for tri in tris {
            let mut out = [0u32; 3];
            for (o, &i) in out.iter_mut().zip(tri) {
                let global = base as i64 + i64::from(i);
                *o = super::index_u32(global, raw.triangles.len(), raw.positions.len(), src.file)?;
            }
            raw.triangles.push(out);
        }
    }
    if raw.triangles.is_empty() {
        // tobj makes no model of vertices that no face uses, so the clean-up would see no
        // vertices either and say "no vertices and no faces" of a file that has vertices.
        let vertices = bytes
            .split(|&b| b == b'\n')
            .filter(|l| {
                l.trim_ascii_start().starts_with(b"v ") || l.trim_ascii_start().starts_with(b"v\t")
            })
            .count();
        if vertices > 0 {
            return Err(MeshError::new(src.file.to_string(), MeshErrorKind::Empty {
                reason: format!("no faces (the file has {vertices} vertices, but no face with 3 or more of them)") }));
        }
    }
    if models.len() > 1 {
        raw.warnings.push(format!(
            "{} OBJ objects/groups merged into one mesh",
            models.len()
        ));
    }
    Ok(raw)
}

/// `values` of object `object` as triples (tobj's flat x, y, z and triangle index arrays), or
/// why not: `count` names what the length counts.
fn triples<'v, T>(values: &'v [T], object: &str, count: &str) -> Result<&'v [[T; 3]], String> {
    let (triples, rest) = values.as_chunks::<3>();
    if !rest.is_empty() {
        return Err(format!(
            "object {object:?}: {count} {} is not a multiple of 3",
            values.len()
        ));
    }
    Ok(triples)
}
