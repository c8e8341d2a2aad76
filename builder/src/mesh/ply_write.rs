//! A small binary little-endian PLY writer for [`SurfaceMesh`]: `float` positions and unit
//! normals, `uchar`/`uint` triangle lists. What `graspdb hand-mesh` and the demo objects
//! write; any PLY viewer (MeshLab, Blender) opens it, and [`crate::mesh::io`] reads it back.

use std::io::Write;
use std::path::Path;

use super::SurfaceMesh;

/// Writes `mesh` to `path` as binary little-endian PLY with normals.
pub fn write_ply(mesh: &SurfaceMesh, path: &Path) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    write_ply_to(mesh, &mut file)?;
    file.flush()
}

/// Writes `mesh` as binary little-endian PLY with normals to any writer.
pub fn write_ply_to(mesh: &SurfaceMesh, out: &mut impl Write) -> std::io::Result<()> {
    write!(
        out,
        "ply\nformat binary_little_endian 1.0\ncomment graspdb\n\
         element vertex {}\n\
         property float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    )?;
    let mut buf = Vec::with_capacity(24 * mesh.positions.len() + 13 * mesh.triangles.len());
    for (i, p) in mesh.positions.iter().enumerate() {
        let n = mesh.normals.get(i).copied().unwrap_or_default();
        for c in [p.x, p.y, p.z, n.x, n.y, n.z] {
            buf.extend_from_slice(&(c as f32).to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        buf.push(3);
        for &v in t {
            buf.extend_from_slice(&v.to_le_bytes());
        }
    }
    out.write_all(&buf)
}
