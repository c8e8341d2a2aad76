//! Every pipeline parameter, with the defaults of design.md. The whole struct is recorded in the
//! store, and a change to any field invalidates what it feeds.

use serde::{Deserialize, Serialize};

/// Parameters of the whole build.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct BuildParameters {
    pub hand_mesh: HandMeshParams,
    pub sampling: SamplingParams,
    pub geodesic: GeodesicParams,
    pub matching: MatchingParams,
    pub adjustment: AdjustmentParams,
    pub stability: StabilityParams,
}

/// Hand mesh by marching cubes over superellipsoid distances (paper §III-A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HandMeshParams {
    /// Grid spacing (m). Paper: 2.2 mm.
    pub grid_spacing: f64,
}

impl Default for HandMeshParams {
    fn default() -> Self {
        HandMeshParams {
            grid_spacing: 0.0022,
        }
    }
}

/// Uniform sampling of object vertices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SamplingParams {
    /// m, the number of sampled vertices. Paper: 1000.
    pub samples: u32,
    /// Seed of the deterministic sampler.
    pub seed: u64,
}

impl Default for SamplingParams {
    fn default() -> Self {
        SamplingParams {
            samples: 1000,
            seed: 0x5A4D_2011,
        }
    }
}

/// Geodesic circles (paper §IV-A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct GeodesicParams {
    /// Outer radius R (m).
    pub radius: f64,
    /// M, circles at radii R·m/M.
    pub circles: u16,
    /// K, points per circle.
    pub points: u16,
}

impl Default for GeodesicParams {
    fn default() -> Self {
        GeodesicParams {
            radius: 0.030,
            circles: 8,
            points: 50,
        }
    }
}

/// QSD and symmetry filters, and dissimilarity ranking (paper §IV-B to §IV-D).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MatchingParams {
    /// ΔS: prune an object patch when |Si_o − Si_h| > ΔS.
    pub shape_index_tolerance: f64,
    /// Fraction of the QSD survivors kept by the symmetry filter (the most symmetric).
    pub symmetry_keep: f64,
    /// How many placements go on to the final configuration.
    pub top_candidates: u32,
}

impl Default for MatchingParams {
    fn default() -> Self {
        MatchingParams {
            shape_index_tolerance: 0.3,
            symmetry_keep: 1.0 / 3.0,
            top_candidates: 50,
        }
    }
}

/// Penetration-free adjustment (paper §V-A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AdjustmentParams {
    /// Maximum palm translation explored (m).
    pub palm_translation: f64,
    /// Maximum palm rotation explored (rad).
    pub palm_rotation: f64,
    /// Number of palm poses sampled.
    pub palm_samples: u32,
    /// Weight of rotation against translation in the pose metric (m per rad).
    pub rotation_weight: f64,
    /// Finger joint step (rad).
    pub finger_step: f64,
    /// Penetration depth tolerated at a contact (m).
    pub penetration_tolerance: f64,
    /// Spacing of the object surface points used for contacts and penetration (m).
    pub surface_spacing: f64,
    /// Seed of the palm neighbourhood sampler.
    pub seed: u64,
}

impl Default for AdjustmentParams {
    fn default() -> Self {
        AdjustmentParams {
            palm_translation: 0.02,
            palm_rotation: 0.35,
            palm_samples: 400,
            rotation_weight: 0.05,
            finger_step: 0.02,
            penetration_tolerance: 0.0005,
            surface_spacing: 0.002,
            seed: 0x5A4D_2011,
        }
    }
}

/// Contacts and Ferrari–Canny stability (paper §V-B).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StabilityParams {
    /// Object points within this radial distance of a hand body are contacts (m). Default
    /// 1 mm: the points where the closed hand actually touches (the fingers stop at zero-depth
    /// contact, the bisection within ~0.1 mm), so ε is computed from contacts a real hand
    /// makes. The paper's rule is 6 mm (`--contact-distance 0.006`); with it, points the hand
    /// does not touch can supply the force closure.
    pub contact_distance: f64,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    /// Edges of the linearised friction cone.
    pub cone_edges: u32,
    /// Contact clusters kept per hand link (k-means), so the 6-D wrench hull stays small.
    pub contacts_per_link: u32,
}

impl Default for StabilityParams {
    fn default() -> Self {
        StabilityParams {
            contact_distance: 0.001,
            friction: 0.5,
            cone_edges: 8,
            contacts_per_link: 2,
        }
    }
}
