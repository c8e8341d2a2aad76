//! Geodesic distance on triangle meshes and geodesic circles (paper §IV-A).
//!
//! [`topology::MeshTopology`] is built once per mesh; [`fast_marching::FastMarching`] is a
//! reusable per-worker workspace running the Kimmel–Sethian fast marching truncated at a radius;
//! [`circles`] turns the distance field into M iso-contours of K points each.

pub mod circles;
pub mod fast_marching;
pub mod topology;

pub use circles::{GeodesicCircles, SPLIT_SIGNIFICANCE};
pub use fast_marching::{FastMarching, GeodesicField};
pub use topology::MeshTopology;
