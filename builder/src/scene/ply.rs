//! PLY export of a [`Scene`]: every part moved into the scene frame and merged into one
//! binary little-endian mesh with per-vertex colours (MeshLab and Blender read them).
//!
//! Vertex properties: `x y z nx ny nz` as float and `red green blue alpha` as uchar (the part's
//! colour, rounded); faces: `list uchar int vertex_indices`. Parts follow each other in scene
//! order, so part `i`'s vertices start at the sum of the vertex counts before it. PLY has no
//! notion of parts: the colours are what tells them apart.

use super::{channel_u8, Scene, SceneError};
use std::path::Path;

/// Writes `scene` merged into one coloured PLY file at `path`.
pub fn write_ply(scene: &Scene, path: &Path) -> Result<(), SceneError> {
    super::write_file(path, &ply_bytes(scene)?)
}

/// The PLY file of `scene`, in memory.
pub fn ply_bytes(scene: &Scene) -> Result<Vec<u8>, SceneError> {
    scene.validate()?;
    let (vertices, faces) = scene.counts();
    if vertices > i32::MAX as usize {
        return Err(SceneError::TooLarge {
            format: "ply",
            reason: format!("{vertices} vertices exceed PLY's int indices"),
        });
    }
    let header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment graspdb scene: {} parts\n\
         element vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\n\
         property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n\
         element face {faces}\nproperty list uchar int vertex_indices\nend_header\n",
        scene.parts.len()
    );
    let mut out = Vec::with_capacity(header.len() + vertices * 28 + faces * 13);
    out.extend_from_slice(header.as_bytes());
    for part in &scene.parts {
        let rgba = part.color.map(channel_u8);
        for (p, n) in part.scene_positions().iter().zip(part.scene_normals()) {
            for c in [p.x, p.y, p.z, n.x, n.y, n.z] {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
            out.extend_from_slice(&rgba);
        }
    }
    let mut base = 0usize;
    for part in &scene.parts {
        for t in &part.mesh.triangles {
            out.push(3);
            for &i in t {
                // In range: validate() checked i < vertex count and the total fits i32.
                out.extend_from_slice(&((base + i as usize) as i32).to_le_bytes());
            }
        }
        base += part.mesh.positions.len();
    }
    Ok(out)
}
