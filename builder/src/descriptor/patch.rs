//! One full [`PatchDescriptor`] (paper §IV-A to §IV-C), and all of them for a sample list.
//!
//! Order of work for one vertex: fast marching to R; M contours; a first resampling of each
//! closed loop from an arbitrary (deterministic) start; the quadric fit of all M×K points in a
//! tangent frame at the centre → κ, λmin, λmax; then each closed loop is resampled again so that
//! point 0 lies exactly on the λmin ray (polar angle 0, the schema's rule); finally Sd (eq. 4)
//! and the normal variation n_{m,k}·n are computed from the final points.

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use graspdb_schema::params::GeodesicParams;
use graspdb_schema::PatchDescriptor;

use super::quadric::{Curvatures, Quadric};
use super::shape_index::{curvedness, shape_index};
use super::symmetry::{symmetry_distance_circles, SymmetryScratch};
use crate::budget::{BudgetError, MemoryBudget, Site};
use crate::geodesic::circles::{
    contour_levels_into, resample_levels_flat, ContourLevel, ContourScratch, FlatCircles,
    GeodesicCircles,
};
use crate::geodesic::{FastMarching, MeshTopology};
use crate::mesh::SurfaceMesh;

/// R, M and K of the geodesic circles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescriptorParams {
    /// Outer radius R (m).
    pub radius: f64,
    /// M, circles at radii R·m/M.
    pub circles: usize,
    /// K, points per circle.
    pub points: usize,
}

impl From<&GeodesicParams> for DescriptorParams {
    fn from(p: &GeodesicParams) -> Self {
        DescriptorParams {
            radius: p.radius,
            circles: p.circles as usize,
            points: p.points as usize,
        }
    }
}

impl Default for DescriptorParams {
    fn default() -> Self {
        DescriptorParams::from(&GeodesicParams::default())
    }
}

/// A descriptor together with the circles it was computed from (for `inspect` and pictures).
#[derive(Debug, Clone, PartialEq)]
pub struct DescribedPatch {
    pub descriptor: PatchDescriptor,
    /// The final circles (start on λmin), with normals negated when the patch was described
    /// with negated normals.
    pub circles: GeodesicCircles,
}

/// Why a patch could not be described.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DescriptorError {
    #[error("vertex {vertex} is out of range (the mesh has {count} vertices)")]
    VertexOutOfRange { vertex: u32, count: usize },
    #[error("invalid geodesic parameters: radius {radius} m, {circles} circles, {points} points (need R > 0, M ≥ 1, 2 ≤ K ≤ 65535, M ≤ 65535)")]
    InvalidParams {
        radius: f64,
        circles: usize,
        points: usize,
    },
    #[error("vertex {vertex} has no usable normal (it touches no face)")]
    NoNormal { vertex: u32 },
    #[error("no geodesic circle could be traced around vertex {vertex} (isolated vertex, or every neighbour beyond reach)")]
    NoContour { vertex: u32 },
    #[error("the quadric fit around vertex {vertex} is degenerate (the circle points do not span the tangent plane)")]
    DegenerateFit { vertex: u32 },
    #[error(transparent)]
    Budget(#[from] BudgetError),
}

/// Reusable per-worker buffers of [`describe_patch_in`]: the contour levels, both resamplings,
/// the frame coordinates and the Sd scratch. With them (and one [`FastMarching`]) a patch
/// allocates only its output vectors once the buffers have grown.
#[derive(Debug, Clone, Default)]
pub struct PatchScratch {
    radii: Vec<f64>,
    levels: Vec<ContourLevel>,
    first: FlatCircles,
    circles: FlatCircles,
    frame_coords: Vec<[f64; 3]>,
    symmetry: SymmetryScratch,
    contour: ContourScratch,
}

/// Describes the patch around `vertex` (paper §IV-A to §IV-C).
///
/// With `negate_normals` (the hand, paper §IV-B) the surface is described as seen from the
/// other side: every normal — the centre's and the circles' — is negated, and the circles are
/// traversed the other way so that they stay counter-clockwise about the (negated) normal.
/// The curvatures then change sign (a convex finger gives Si ≈ −1).
pub fn describe_patch(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    fm: &mut FastMarching,
    vertex: u32,
    params: &DescriptorParams,
    negate_normals: bool,
) -> Result<DescribedPatch, DescriptorError> {
    let mut scratch = PatchScratch::default();
    let descriptor =
        describe_patch_in(mesh, topo, fm, &mut scratch, vertex, params, negate_normals)?;
    let circles = scratch.circles.to_circles(&scratch.levels);
    Ok(DescribedPatch {
        descriptor,
        circles,
    })
}

/// [`describe_patch`] without the circles, with reusable buffers (the batch path).
pub fn describe_patch_in(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    fm: &mut FastMarching,
    scratch: &mut PatchScratch,
    vertex: u32,
    params: &DescriptorParams,
    negate_normals: bool,
) -> Result<PatchDescriptor, DescriptorError> {
    let count = mesh.vertex_count();
    let (Some(&centre), Some(&vertex_normal)) = (
        mesh.positions.get(vertex as usize),
        mesh.normals.get(vertex as usize),
    ) else {
        return Err(DescriptorError::VertexOutOfRange { vertex, count });
    };
    let DescriptorParams {
        radius,
        circles: m,
        points: k,
    } = *params;
    if !(radius > 0.0 && radius.is_finite()) || m == 0 || m > 65535 || !(2..=65535).contains(&k) {
        return Err(DescriptorError::InvalidParams {
            radius,
            circles: m,
            points: k,
        });
    }
    let len = vertex_normal.norm();
    if len.is_nan() || len <= 0.5 {
        return Err(DescriptorError::NoNormal { vertex });
    }
    let sign = if negate_normals { -1.0 } else { 1.0 };
    let n = vertex_normal * (sign / len);

    let PatchScratch {
        radii,
        levels,
        first,
        circles,
        frame_coords,
        symmetry,
        contour,
    } = scratch;
    let field = fm.run(mesh, topo, vertex, radius);
    radii.clear();
    radii.extend((1..=m).map(|i| radius * i as f64 / m as f64));
    contour_levels_into(mesh, topo, &field, radii, contour, levels);
    if negate_normals {
        for poly in levels.iter_mut().filter_map(|l| l.polyline.as_mut()) {
            poly.reverse();
            poly.normals.iter_mut().for_each(|x| *x = -*x);
        }
    }

    // A deterministic tangent basis (i, j, k = n) for the fit.
    let helper = if n.x.abs() < 0.6 {
        Vector3::x()
    } else if n.y.abs() < 0.6 {
        Vector3::y()
    } else {
        Vector3::z()
    };
    // Start the fitting resampling on an intrinsic direction, so that its points (and the fit)
    // follow a rigid motion of the mesh: towards the contour point farthest from the centre.
    // The world-axis helper is only the fallback when that direction is degenerate.
    let farthest = levels
        .iter()
        .filter_map(|l| l.polyline.as_ref())
        .flat_map(|poly| poly.points.iter())
        .map(|q| q - centre)
        .map(|d| d - n * d.dot(&n))
        .fold(Vector3::zeros(), |best, d| {
            if d.norm_squared() > best.norm_squared() {
                d
            } else {
                best
            }
        });
    let bi = if farthest.norm() > 1e-12 {
        farthest.normalize()
    } else {
        (helper - n * helper.dot(&n)).normalize()
    };
    let bj = n.cross(&bi);

    if !resample_levels_flat(levels, &centre, &n, &bi, k, first) {
        return Err(DescriptorError::NoContour { vertex });
    }
    let local = |q: &Point3<f64>| {
        let d = q - centre;
        [d.dot(&bi), d.dot(&bj), d.dot(&n)]
    };
    let quadric = Quadric::fit(first.points.iter().map(local), radius)
        .ok_or(DescriptorError::DegenerateFit { vertex })?;
    let curv = Curvatures::from_quadric(&quadric, radius);
    let mut lambda_min = (bi * curv.dir_min.x + bj * curv.dir_min.y).normalize();
    if !curv.umbilic {
        // Fix the sign of λmin intrinsically (so it follows a rigid motion): the third moment
        // of the circle points along λmin is made non-negative.
        let m3: f64 = first
            .points
            .iter()
            .map(|q| (q - centre).dot(&lambda_min).powi(3))
            .sum();
        if m3 < 0.0 {
            lambda_min = -lambda_min;
        }
    }
    let lambda_max = n.cross(&lambda_min);

    if !resample_levels_flat(levels, &centre, &n, &lambda_min, k, circles) {
        return Err(DescriptorError::NoContour { vertex });
    }

    frame_coords.clear();
    frame_coords.extend(circles.points.iter().map(|q| {
        let d = q - centre;
        [d.dot(&lambda_min), d.dot(&lambda_max), d.dot(&n)]
    }));
    let sd = symmetry_distance_circles(frame_coords, k, symmetry);
    let normal_variation: Vec<f32> = circles.normals.iter().map(|x| x.dot(&n) as f32).collect();

    Ok(PatchDescriptor {
        vertex,
        position: [centre.x, centre.y, centre.z],
        frame: [
            [lambda_min.x, lambda_min.y, lambda_min.z],
            [lambda_max.x, lambda_max.y, lambda_max.z],
            [n.x, n.y, n.z],
        ],
        kappa_min: curv.kappa_min,
        kappa_max: curv.kappa_max,
        shape_index: shape_index(&curv),
        curvedness: curvedness(&curv),
        symmetry_distance: sd,
        umbilic: curv.umbilic,
        circles: m as u16,
        points: k as u16,
        normal_variation,
        circle_complete: circles.complete.clone(),
    })
}

/// Describes every vertex of `samples` in parallel (rayon, one [`FastMarching`] workspace per
/// worker), building the topology once. Results are in `samples` order. Within the default
/// [`MemoryBudget`]; over it, every sample is [`DescriptorError::Budget`].
pub fn describe_samples(
    mesh: &SurfaceMesh,
    samples: &[u32],
    params: &DescriptorParams,
) -> Vec<Result<PatchDescriptor, DescriptorError>> {
    describe_samples_within(mesh, samples, params, &MemoryBudget::default())
        .unwrap_or_else(|e| vec![Err(DescriptorError::Budget(e)); samples.len()])
}

/// [`describe_samples`] within `budget`: [`describe_bytes`] is checked before the topology,
/// the marching workspaces or the descriptors are allocated.
pub fn describe_samples_within(
    mesh: &SurfaceMesh,
    samples: &[u32],
    params: &DescriptorParams,
    budget: &MemoryBudget,
) -> Result<Vec<Result<PatchDescriptor, DescriptorError>>, BudgetError> {
    check_describe(mesh, samples.len(), params, budget)?;
    let topo = MeshTopology::new(mesh);
    Ok(describe_samples_with(mesh, &topo, samples, params, false))
}

/// Checks [`describe_bytes`] of describing `samples` vertices of `mesh` (with as many
/// marching workspaces as rayon has threads) against `budget`.
pub fn check_describe(
    mesh: &SurfaceMesh,
    samples: usize,
    params: &DescriptorParams,
    budget: &MemoryBudget,
) -> Result<(), BudgetError> {
    let (n, f) = (mesh.vertex_count(), mesh.triangles.len());
    let samples = samples.min(n);
    let workers = rayon::current_num_threads();
    budget.check(
        Site::Geodesic,
        describe_bytes(n, f, samples, params, workers),
        || {
            format!(
                "{samples} samples of a mesh of {n} vertices and {f} faces, {} circles × {} \
                 points, {workers} workers",
                params.circles, params.points
            )
        },
    )
}

/// Bytes of describing `samples` vertices of a mesh of `vertices` and `faces` with `workers`
/// parallel workspaces, counted from the data structures themselves:
/// - the farthest-point sampler that picks the samples: index, position, distance and area
///   weight per vertex (4 + 24 + 8 + 8) and its blocks (≈ 1 per 64 vertices);
/// - the [`MeshTopology`]: 24 per vertex (offsets and flags), and per face its corner
///   incidences (12), neighbours (12), the edge list it sorts (36), three virtual vertices,
///   three corner frames (3 × 40) and up to three virtual users (12);
/// - per worker, one [`FastMarching`] (distance and state per vertex, 9) whose heap and
///   touched list can hold every vertex (16 + 4), and the per-patch scratch (M·K points and
///   normals, twice, ≈ 128 per circle point);
/// - per sample, the [`PatchDescriptor`] with its M·K normal variations (f32), M flags and
///   two allocations' overhead (2 × 32), inside a `Result`.
pub fn describe_bytes(
    vertices: usize,
    faces: usize,
    samples: usize,
    params: &DescriptorParams,
    workers: usize,
) -> f64 {
    let (n, f, s, w) = (
        vertices as f64,
        faces as f64,
        samples as f64,
        workers.max(1) as f64,
    );
    let mk = params.circles as f64 * params.points as f64;
    let sampler = n * 44.0 + (n / 64.0).ceil() * 72.0;
    let virtual_vertex = std::mem::size_of::<Option<crate::geodesic::topology::VirtualVertex>>();
    let topology = n * 24.0 + f * (12.0 + 12.0 + 36.0 + 3.0 * virtual_vertex as f64 + 120.0 + 12.0);
    let marching = n * (9.0 + 16.0 + 4.0) + mk * 128.0;
    let descriptor = std::mem::size_of::<Result<PatchDescriptor, DescriptorError>>() as f64
        + mk * 4.0
        + params.circles as f64
        + 64.0;
    sampler + topology + w * marching + s * descriptor
}

/// [`describe_samples`] with a prebuilt topology and the normal-negation flag (for the hand).
pub fn describe_samples_with(
    mesh: &SurfaceMesh,
    topo: &MeshTopology,
    samples: &[u32],
    params: &DescriptorParams,
    negate_normals: bool,
) -> Vec<Result<PatchDescriptor, DescriptorError>> {
    samples
        .par_iter()
        .map_init(
            || {
                (
                    FastMarching::new(mesh.vertex_count()),
                    PatchScratch::default(),
                )
            },
            |(fm, scratch), &v| {
                describe_patch_in(mesh, topo, fm, scratch, v, params, negate_normals)
            },
        )
        .collect()
}
