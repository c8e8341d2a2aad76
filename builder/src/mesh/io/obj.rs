//! Wavefront OBJ through `tobj` (built with `use_f64`, so positions stay `f64`).
//!
//! Faces are read with position indices only (`single_index: false`), so vertices split at UV
//! or normal seams share one position index; groups and objects are merged into one soup and
//! their shared border vertices are welded later by position. Materials are never loaded.

use std::io::Cursor;

use nalgebra::Point3;

use super::{MeshError, MeshFormat, RawMesh};

pub(super) fn parse(bytes: &[u8], origin: &str) -> Result<RawMesh, MeshError> {
    let malformed = |reason: String| MeshError::malformed(origin, MeshFormat::Obj, reason);
    if std::str::from_utf8(bytes).is_err() {
        return Err(malformed("not UTF-8 text (binary data?)".to_string()));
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
        tobj::LoadError::FaceVertexOutOfBounds => MeshError::IndexOutOfRange {
            file: origin.to_string(),
            detail: "a face refers to a vertex that is not defined".to_string(),
        },
        other => malformed(format!("tobj: {other}")),
    })?;

    let mut raw = RawMesh::default();
    for model in &models {
        let mesh = &model.mesh;
        let base = raw.positions.len();
        let (chunks, rest) = mesh.positions.as_chunks::<3>();
        if !rest.is_empty() {
            return Err(malformed(format!(
                "object {:?} has a position array whose length {} is not a multiple of 3",
                model.name,
                mesh.positions.len()
            )));
        }
        raw.positions
            .extend(chunks.iter().map(|&[x, y, z]| Point3::new(x, y, z)));
        let (tris, rest) = mesh.indices.as_chunks::<3>();
        if !rest.is_empty() {
            return Err(malformed(format!(
                "object {:?}: triangulated index count {} is not a multiple of 3",
                model.name,
                mesh.indices.len()
            )));
        }
        for tri in tris {
            let mut out = [0u32; 3];
            for (o, &i) in out.iter_mut().zip(tri) {
                let global = base as i64 + i64::from(i);
                *o = super::index_u32(global, raw.triangles.len(), raw.positions.len(), origin)?;
            }
            raw.triangles.push(out);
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
