//! The graspdb geometry pipeline, after Li, Saut, Cortés, Siméon and Sidobre, "Finding
//! Enveloping Grasps by Matching Continuous Surfaces" (2011). Geometry only: no store I/O and
//! no printing (the batch driver that writes stores lives in `graspdb-app`).
//!
//! Stages, in pipeline order: [`hand`] (superellipsoid hand model → closed hand mesh),
//! [`mesh`] (object mesh input, clean-up, sampling), [`geodesic`] (fast marching, geodesic
//! circles), [`descriptor`] (QSD shape index, symmetry distance), [`matching`] (filters,
//! dissimilarity, placements), [`collision`], [`adjustment`] (penetration-free configuration),
//! [`stability`] (contacts, Ferrari–Canny ε) and [`scene`] (export and render). [`budget`] is
//! the per-object memory budget every input-driven allocation is checked against first.

pub mod adjustment;
pub mod budget;
pub mod collision;
pub mod descriptor;
pub mod geodesic;
pub mod hand;
pub mod kmeans;
pub mod matching;
pub mod mesh;
pub mod pipeline;
pub mod rng;
pub mod scene;
pub mod stability;
