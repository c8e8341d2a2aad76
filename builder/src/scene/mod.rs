//! Scenes for people to look at: the object, the posed hand and the contacts of a grasp, as
//! in the paper's Figs. 6–12, exported to binary glTF ([`glb`]) or coloured PLY ([`ply`]) and
//! rendered headless to PNG ([`raster`], [`grid`] for the `--top N` tiles).
//!
//! A [`Scene`] is a flat list of [`Part`]s, each a [`SurfaceMesh`] in its own frame with a
//! pose "scene ← part" and one RGBA colour. The scene frame is the object frame (design.md:
//! the mesh file's coordinates times the build scale), so a grasp's pose (object ← hand
//! root) is the hand part's pose unchanged.

pub mod font;
pub mod glb;
pub mod grid;
pub mod ply;
pub mod primitives;
pub mod raster;

use crate::mesh::SurfaceMesh;
use nalgebra::{Isometry3, Point3, Vector3};
use std::path::PathBuf;

/// Linear RGBA colour, each channel in [0, 1].
pub type Rgba = [f32; 4];

/// The palette of the pictures: a light object, a hand in a contrasting warm colour, and the
/// paper's Fig. 7 yellow contact points with green normals.
pub mod palette {
    use super::Rgba;
    /// Objects: a light blue-grey that shades well.
    pub const OBJECT: Rgba = [0.62, 0.70, 0.80, 1.0];
    /// Hands: an orange that contrasts with [`OBJECT`] in hue and in brightness.
    pub const HAND: Rgba = [0.90, 0.45, 0.15, 1.0];
    /// Contact points (yellow, paper Fig. 7).
    pub const CONTACT: Rgba = [1.0, 0.88, 0.0, 1.0];
    /// Contact normals (green, paper Fig. 7).
    pub const NORMAL: Rgba = [0.10, 0.75, 0.20, 1.0];
}

/// Everything that can go wrong while building, exporting or rendering a scene. Messages name
/// the part or the file at fault.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("scene has no parts to export or render")]
    Empty,
    #[error("part {part:?}: {reason}")]
    InvalidPart { part: String, reason: String },
    #[error("scene is too large for {format}: {reason}")]
    TooLarge {
        format: &'static str,
        reason: String,
    },
    #[error("image size {width}x{height} is invalid: {reason}")]
    InvalidImageSize {
        width: u32,
        height: u32,
        reason: String,
    },
    #[error("unknown view {0:?}: expected iso, front, side or top")]
    UnknownView(String),
    #[error(transparent)]
    Budget(#[from] crate::budget::BudgetError),
    #[error("could not write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("could not encode {what}: {reason}")]
    Encode { what: &'static str, reason: String },
}

/// One coloured mesh of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Node name in glTF, and what error messages call the part.
    pub name: String,
    /// Geometry in the part's own frame.
    pub mesh: SurfaceMesh,
    /// Colour of the whole part.
    pub color: Rgba,
    /// Drawn through nearer parts (rasteriser only): where hidden, blended half-and-half
    /// over what hides it, so the contacts of an enveloping grasp stay visible through the
    /// fingers. `Scene::add` sets `false`; `Scene::add_contacts` sets it for the markers.
    pub xray: bool,
    /// Scene ← part.
    pub pose: Isometry3<f64>,
}

impl Part {
    /// Checks what every exporter and the rasteriser rely on, so that none of them can panic
    /// on a mesh read from a file or a store: indices in range, finite positions and pose, a
    /// normal per vertex, a colour in [0, 1].
    pub fn validate(&self) -> Result<(), SceneError> {
        let bad = |reason: String| SceneError::InvalidPart {
            part: self.name.clone(),
            reason,
        };
        let n = self.mesh.positions.len();
        if self.mesh.normals.len() != n {
            return Err(bad(format!(
                "{} normals for {} vertices",
                self.mesh.normals.len(),
                n
            )));
        }
        if n > u32::MAX as usize {
            return Err(bad(format!("{n} vertices do not fit 32-bit indices")));
        }
        if let Some((f, t)) = self
            .mesh
            .triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&i| i as usize >= n))
        {
            return Err(bad(format!(
                "triangle {f} {t:?} indexes past the {n} vertices"
            )));
        }
        if let Some(i) = self
            .mesh
            .positions
            .iter()
            .position(|p| !p.coords.iter().all(|v| v.is_finite()))
        {
            return Err(bad(format!("vertex {i} is not finite")));
        }
        if let Some(i) = self
            .mesh
            .normals
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(bad(format!("normal {i} is not finite")));
        }
        let t = &self.pose.translation.vector;
        let q = self.pose.rotation.coords;
        if !t.iter().chain(q.iter()).all(|v| v.is_finite()) {
            return Err(bad("pose is not finite".into()));
        }
        if !self
            .color
            .iter()
            .all(|c| c.is_finite() && (0.0..=1.0).contains(c))
        {
            return Err(bad(format!("colour {:?} is outside [0, 1]", self.color)));
        }
        Ok(())
    }

    /// Vertex positions in the scene frame.
    pub fn scene_positions(&self) -> Vec<Point3<f64>> {
        self.mesh.positions.iter().map(|p| self.pose * p).collect()
    }

    /// Vertex normals in the scene frame.
    pub fn scene_normals(&self) -> Vec<Vector3<f64>> {
        self.mesh
            .normals
            .iter()
            .map(|n| self.pose.rotation * n)
            .collect()
    }
}

/// Sizes of the contact markers of [`Scene::add_contacts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactStyle {
    /// Radius of the yellow contact spheres (m).
    pub sphere_radius: f64,
    /// Length of the green normal arrows, tail to tip (m).
    pub arrow_length: f64,
    /// Radius of the arrow shafts (m); heads are twice as wide.
    pub arrow_radius: f64,
}

impl ContactStyle {
    /// Markers scaled to a scene of the given size (e.g. the object's bounding-box diagonal),
    /// so they read at the same size in every picture: spheres 2.5 % of it, arrows 10 %.
    pub fn for_extent(extent: f64) -> ContactStyle {
        let e = if extent.is_finite() && extent > 0.0 {
            extent
        } else {
            0.3
        };
        ContactStyle {
            sphere_radius: 0.025 * e,
            arrow_length: 0.10 * e,
            arrow_radius: 0.004 * e,
        }
    }
}

/// A contact to draw: a point on the object and the object's outward unit normal there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactMarker {
    pub point: Point3<f64>,
    pub normal: Vector3<f64>,
}

/// One superellipsoid of a posed hand, e.g. from the hand's forward kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandBody {
    /// Hand root ← body.
    pub pose: Isometry3<f64>,
    /// Semi-axes a1, a2, a3 (m).
    pub semi_axes: [f64; 3],
    /// Exponents ε1, ε2.
    pub exponents: [f64; 2],
}

/// The union of a posed hand's superellipsoids as one mesh in the hand root frame: each
/// body meshed exactly ([`primitives::superellipsoid`], 24 × 16) and the meshes
/// concatenated. Overlaps are left in place, which a z-buffer and a viewer draw correctly;
/// the welded single-surface hand mesh is the hand stage's (`hand::hand_mesh`).
pub fn hand_body_mesh(bodies: &[HandBody]) -> SurfaceMesh {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut normals = Vec::new();
    for b in bodies {
        let m = primitives::superellipsoid(b.semi_axes, b.exponents, 24, 16);
        let base = positions.len() as u32;
        positions.extend(m.positions.iter().map(|p| b.pose * p));
        normals.extend(m.normals.iter().map(|n| b.pose.rotation * n));
        triangles.extend(m.triangles.iter().map(|t| t.map(|i| i + base)));
    }
    SurfaceMesh {
        positions,
        triangles,
        normals,
    }
}

/// A list of coloured parts in one frame (the object frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    pub parts: Vec<Part>,
}

impl Scene {
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Adds a part and returns its index.
    pub fn add(
        &mut self,
        name: impl Into<String>,
        mesh: SurfaceMesh,
        color: Rgba,
        pose: Isometry3<f64>,
    ) -> usize {
        self.parts.push(Part {
            name: name.into(),
            mesh,
            color,
            xray: false,
            pose,
        });
        self.parts.len() - 1
    }

    /// Adds one yellow sphere per contact and one green arrow along its normal, pointing out
    /// of the object from the contact point, as in the paper's Fig. 7. Parts are named
    /// `{prefix}contact_{i}` and `{prefix}normal_{i}`. Contacts with a zero or non-finite
    /// normal get the sphere but no arrow.
    pub fn add_contacts(&mut self, prefix: &str, contacts: &[ContactMarker], style: ContactStyle) {
        let sphere = primitives::uv_sphere(style.sphere_radius, 16, 10);
        for (i, c) in contacts.iter().enumerate() {
            let k = self.add(
                format!("{prefix}contact_{i}"),
                sphere.clone(),
                palette::CONTACT,
                Isometry3::translation(c.point.x, c.point.y, c.point.z),
            );
            if let Some(p) = self.parts.get_mut(k) {
                p.xray = true;
            }
            if let Some(arrow) = primitives::arrow(
                &c.point,
                &c.normal,
                style.arrow_length,
                style.arrow_radius,
                12,
            ) {
                let k = self.add(
                    format!("{prefix}normal_{i}"),
                    arrow,
                    palette::NORMAL,
                    Isometry3::identity(),
                );
                if let Some(p) = self.parts.get_mut(k) {
                    p.xray = true;
                }
            }
        }
    }

    /// Validates every part (see [`Part::validate`]) and that there is at least one.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.parts.is_empty() {
            return Err(SceneError::Empty);
        }
        self.parts.iter().try_for_each(Part::validate)
    }

    /// Axis-aligned bounds of every vertex in the scene frame, or `None` when the scene has
    /// no vertices.
    pub fn bounds(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        self.parts
            .iter()
            .flat_map(|p| p.mesh.positions.iter().map(move |v| p.pose * v))
            .fold(None, |acc, v| match acc {
                None => Some((v, v)),
                Some((lo, hi)) => Some((lo.inf(&v), hi.sup(&v))),
            })
    }

    /// Total vertex and triangle counts over all parts.
    pub fn counts(&self) -> (usize, usize) {
        self.parts.iter().fold((0, 0), |(v, t), p| {
            (v + p.mesh.positions.len(), t + p.mesh.triangles.len())
        })
    }
}

/// Converts a colour channel in [0, 1] to a byte, rounding.
pub(crate) fn channel_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Writes `bytes` to `path`, naming the path in the error (shared by the glb and PLY writers).
fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), SceneError> {
    use std::io::Write;
    let io = |source| SceneError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = std::fs::File::create(path).map_err(io)?;
    file.write_all(bytes).map_err(io)?;
    file.flush().map_err(io)
}
