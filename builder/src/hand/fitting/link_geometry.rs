//! A link's collision geometry as a robot description gives it: primitives (sphere, box,
//! cylinder, capsule) and triangle meshes, each posed in the link frame. The fitter reads it
//! through three queries: a triangulated surface to sample, point containment, and a bounding
//! box.

use super::mesh_inside::MeshInside;
use nalgebra::{Isometry3, Point3, Vector3};

/// One collision shape in its own frame. Cylinders and capsules run along their z axis (the
/// URDF and MJCF convention).
#[derive(Debug, Clone, PartialEq)]
pub enum CollisionShape {
    Sphere {
        radius: f64,
    },
    /// A box of half-extents (x, y, z).
    Cuboid {
        half_extents: [f64; 3],
    },
    /// A cylinder of `radius` from z = −`half_length` to +`half_length`.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    /// A capsule: the cylinder of `radius` and `half_length` (of its straight part) capped by
    /// two hemispheres, so it spans z ∈ [−half_length − radius, half_length + radius].
    Capsule {
        radius: f64,
        half_length: f64,
    },
    /// A triangle mesh: a closed surface, or a CAD triangle soup (not closed, winding not
    /// consistent); its inside is decided by ray parity voted over six directions.
    Mesh {
        positions: Vec<Point3<f64>>,
        triangles: Vec<[u32; 3]>,
    },
}

/// A collision shape posed in the link frame (`pose` is link ← shape).
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionPart {
    pub shape: CollisionShape,
    pub pose: Isometry3<f64>,
}

/// All collision geometry of one link, in the link frame. The link's volume is the union of
/// its parts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinkGeometry {
    pub parts: Vec<CollisionPart>,
}

impl LinkGeometry {
    /// A link made of one triangle mesh given in the link frame.
    pub fn from_mesh(positions: Vec<Point3<f64>>, triangles: Vec<[u32; 3]>) -> LinkGeometry {
        LinkGeometry {
            parts: vec![CollisionPart {
                shape: CollisionShape::Mesh {
                    positions,
                    triangles,
                },
                pose: Isometry3::identity(),
            }],
        }
    }
}

/// A part prepared for the queries: its surface triangulated in the link frame and its
/// containment test.
#[derive(Debug, Clone)]
pub(crate) struct PreparedPart {
    pub shape: CollisionShape,
    /// shape ← link.
    pub inv_pose: Isometry3<f64>,
    /// The surface in the link frame (primitives tessellated).
    pub positions: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    inside: Option<MeshInside>,
}

/// Segments around a circle when a primitive is tessellated for surface sampling.
const SEGMENTS: usize = 48;

impl PreparedPart {
    pub fn new(part: &CollisionPart) -> PreparedPart {
        let (local_pos, triangles) = tessellate(&part.shape);
        let positions: Vec<Point3<f64>> = local_pos.iter().map(|p| part.pose * p).collect();
        let inside = match &part.shape {
            CollisionShape::Mesh {
                positions,
                triangles,
            } => Some(MeshInside::new(positions, triangles)),
            _ => None,
        };
        PreparedPart {
            shape: part.shape.clone(),
            inv_pose: part.pose.inverse(),
            positions,
            triangles,
            inside,
        }
    }

    /// True when the link-frame point `p` is inside this part.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        let q = self.inv_pose * p;
        match &self.shape {
            CollisionShape::Sphere { radius } => q.coords.norm_squared() <= radius * radius,
            CollisionShape::Cuboid { half_extents: h } => {
                q.x.abs() <= h[0] && q.y.abs() <= h[1] && q.z.abs() <= h[2]
            }
            CollisionShape::Cylinder {
                radius,
                half_length,
            } => q.z.abs() <= *half_length && q.x * q.x + q.y * q.y <= radius * radius,
            CollisionShape::Capsule {
                radius,
                half_length,
            } => {
                let z = q.z.clamp(-half_length, *half_length);
                (q.coords - Vector3::new(0.0, 0.0, z)).norm_squared() <= radius * radius
            }
            CollisionShape::Mesh { .. } => self.inside.as_ref().is_some_and(|m| m.contains(&q)),
        }
    }
}

/// The link geometry with every part prepared.
#[derive(Debug, Clone)]
pub(crate) struct PreparedLink {
    pub parts: Vec<PreparedPart>,
}

impl PreparedLink {
    pub fn new(geometry: &LinkGeometry) -> PreparedLink {
        PreparedLink {
            parts: geometry.parts.iter().map(PreparedPart::new).collect(),
        }
    }

    /// True when the link-frame point is inside some part.
    pub fn contains(&self, p: &Point3<f64>) -> bool {
        self.parts.iter().any(|part| part.contains(p))
    }

    /// Bounding box of every part's surface (link frame); `None` when there is none.
    pub fn aabb(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        aabb_of(self.parts.iter().flat_map(|p| p.positions.iter()))
    }

    /// `n` points on the parts' surfaces, area-weighted, from `rng`, each with its part
    /// index. Points of a part that lie inside another part are kept.
    pub fn surface_samples(&self, n: usize, rng: &mut SplitMix) -> Vec<(usize, Point3<f64>)> {
        let tris: Vec<(usize, &PreparedPart, &[u32; 3])> = self
            .parts
            .iter()
            .enumerate()
            .flat_map(|(k, p)| p.triangles.iter().map(move |t| (k, p, t)))
            .collect();
        let positions = |p: &PreparedPart, t: &[u32; 3]| {
            let v = |i: u32| {
                p.positions
                    .get(i as usize)
                    .copied()
                    .unwrap_or_else(Point3::origin)
            };
            (v(t[0]), v(t[1]), v(t[2]))
        };
        let areas: Vec<f64> = tris
            .iter()
            .map(|(_, p, t)| {
                let (a, b, c) = positions(p, t);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .collect();
        sample_triangles(&areas, n, rng, |i, u, v| {
            let (k, p, t) = tris[i];
            let (a, b, c) = positions(p, t);
            (k, a + (b - a) * u + (c - a) * v)
        })
    }
}

/// Area-weighted samples: `point(i, u, v)` maps barycentric (u, v) on triangle `i`.
pub(crate) fn sample_triangles<T>(
    areas: &[f64],
    n: usize,
    rng: &mut SplitMix,
    point: impl Fn(usize, f64, f64) -> T,
) -> Vec<T> {
    let mut cumulative = Vec::with_capacity(areas.len());
    let mut total = 0.0;
    for a in areas {
        total += if a.is_finite() { *a } else { 0.0 };
        cumulative.push(total);
    }
    if total.is_nan() || total <= 0.0 {
        return Vec::new();
    }
    (0..n)
        .map(|_| {
            let target = rng.next_f64() * total;
            let i = cumulative
                .partition_point(|&c| c <= target)
                .min(areas.len() - 1);
            let (mut u, mut v) = (rng.next_f64(), rng.next_f64());
            if u + v > 1.0 {
                u = 1.0 - u;
                v = 1.0 - v;
            }
            point(i, u, v)
        })
        .collect()
}

/// Component-wise bounds of a set of points.
pub(crate) fn aabb_of<'a>(
    points: impl Iterator<Item = &'a Point3<f64>>,
) -> Option<(Point3<f64>, Point3<f64>)> {
    let mut bounds: Option<(Point3<f64>, Point3<f64>)> = None;
    for p in points {
        bounds = Some(match bounds {
            None => (*p, *p),
            Some((lo, hi)) => (lo.inf(p), hi.sup(p)),
        });
    }
    bounds
}

/// The deterministic sample stream (SplitMix64) the fitter draws from, shared with the rest
/// of the builder.
pub use crate::rng::SplitMix64 as SplitMix;

/// The surface of a shape as triangles in the shape frame (primitives tessellated with
/// [`SEGMENTS`] around).
pub(super) fn tessellate(shape: &CollisionShape) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    match shape {
        CollisionShape::Mesh {
            positions,
            triangles,
        } => (positions.clone(), triangles.clone()),
        CollisionShape::Cuboid { half_extents: h } => {
            crate::mesh::cuboid_surface(h.map(|v| -v), *h)
        }
        CollisionShape::Sphere { radius } => revolve(&profile_arc(*radius, 0.0, SEGMENTS / 2)),
        CollisionShape::Capsule {
            radius,
            half_length,
        } => revolve(&profile_arc(*radius, *half_length, SEGMENTS / 2)),
        CollisionShape::Cylinder {
            radius,
            half_length,
        } => revolve(&[
            (0.0, -half_length),
            (*radius, -half_length),
            (*radius, *half_length),
            (0.0, *half_length),
        ]),
    }
}

/// (ρ, z) from the south pole to the north pole of a capsule (a sphere when `half_length` = 0).
fn profile_arc(radius: f64, half_length: f64, steps: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(steps + 2);
    let half = steps / 2;
    for i in 0..=steps {
        let t = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / steps as f64;
        let shift = if i < half {
            -half_length
        } else if i > half {
            half_length
        } else {
            -half_length
        };
        out.push((radius * t.cos(), radius * t.sin() + shift));
        if i == half && half_length > 0.0 {
            out.push((radius * t.cos(), radius * t.sin() + half_length));
        }
    }
    out
}

/// The surface of revolution about z of a (ρ, z) profile that starts and ends on the axis.
fn revolve(profile: &[(f64, f64)]) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let mut pos = Vec::new();
    for &(rho, z) in profile {
        for k in 0..SEGMENTS {
            let phi = std::f64::consts::TAU * k as f64 / SEGMENTS as f64;
            pos.push(Point3::new(rho * phi.cos(), rho * phi.sin(), z));
        }
    }
    let mut tris = Vec::new();
    let ring = |r: usize, k: usize| (r * SEGMENTS + k % SEGMENTS) as u32;
    for r in 0..profile.len().saturating_sub(1) {
        for k in 0..SEGMENTS {
            tris.push([ring(r, k), ring(r, k + 1), ring(r + 1, k + 1)]);
            tris.push([ring(r, k), ring(r + 1, k + 1), ring(r + 1, k)]);
        }
    }
    (pos, tris)
}
