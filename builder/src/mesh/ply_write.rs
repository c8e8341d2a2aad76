//! The one PLY writer for a [`SurfaceMesh`]: `float` positions and unit normals, triangle
//! lists, binary little-endian (the default) or ASCII, with the header comments a caller
//! gives. What `graspdb hand-mesh` and the demo objects write; any PLY viewer (MeshLab,
//! Blender) opens it, and [`crate::mesh::io`] reads it back.

use std::io::Write;
use std::path::Path;

use super::SurfaceMesh;

/// How [`write_ply_with`] writes a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct PlyOptions {
    /// ASCII instead of binary little-endian.
    pub ascii: bool,
    /// Header comment lines, in order, each without the `comment ` keyword.
    pub comments: Vec<String>,
    /// Face indices as `int` instead of `uint` (`graspdb hand-mesh` has always written `int`).
    pub signed_indices: bool,
}

impl Default for PlyOptions {
    /// Binary, `uint` indices, one comment `graspdb` (the bytes of the committed demo mug).
    fn default() -> Self {
        PlyOptions {
            ascii: false,
            comments: vec!["graspdb".to_string()],
            signed_indices: false,
        }
    }
}

/// Writes `mesh` to `path` as binary little-endian PLY with normals, in place (a test and
/// example helper: a command's `--out` goes through the CLI's atomic writer instead).
pub fn write_ply(mesh: &SurfaceMesh, path: &Path) -> std::io::Result<()> {
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    write_ply_to(mesh, &mut file)?;
    file.flush()
}

/// Writes `mesh` as binary little-endian PLY with normals ([`PlyOptions::default`]) to any
/// writer.
pub fn write_ply_to(mesh: &SurfaceMesh, out: &mut impl Write) -> std::io::Result<()> {
    write_ply_with(mesh, &PlyOptions::default(), out)
}

/// Writes `mesh` as PLY with normals, as `opts` says, to any writer. A vertex without a
/// normal gets (0, 0, 0).
pub fn write_ply_with(
    mesh: &SurfaceMesh,
    opts: &PlyOptions,
    out: &mut impl Write,
) -> std::io::Result<()> {
    let format = if opts.ascii {
        "ascii"
    } else {
        "binary_little_endian"
    };
    let mut header = format!("ply\nformat {format} 1.0\n");
    for c in &opts.comments {
        // A line break would end the comment and corrupt the header.
        header.push_str(&format!("comment {}\n", c.replace(['\n', '\r'], " ")));
    }
    let index = if opts.signed_indices { "int" } else { "uint" };
    header.push_str(&format!(
        "element vertex {}\n\
         property float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         element face {}\nproperty list uchar {index} vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    ));
    out.write_all(header.as_bytes())?;
    let vertices = mesh.positions.iter().enumerate().map(|(i, p)| {
        let n = mesh.normals.get(i).copied().unwrap_or_default();
        [p.x, p.y, p.z, n.x, n.y, n.z].map(|c| c as f32)
    });
    if opts.ascii {
        for v in vertices {
            writeln!(out, "{} {} {} {} {} {}", v[0], v[1], v[2], v[3], v[4], v[5])?;
        }
        for t in &mesh.triangles {
            writeln!(out, "3 {} {} {}", t[0], t[1], t[2])?;
        }
        return Ok(());
    }
    let mut buf = Vec::with_capacity(24 * mesh.positions.len() + 13 * mesh.triangles.len());
    for v in vertices {
        for c in v {
            buf.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        buf.push(3);
        for &v in t {
            // Same bytes for `int` and `uint` below 2^31; a mesh is far smaller.
            buf.extend_from_slice(&v.to_le_bytes());
        }
    }
    out.write_all(&buf)
}
