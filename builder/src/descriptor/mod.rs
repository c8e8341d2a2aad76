//! Local surface descriptors (paper §IV-B, §IV-C): the quadric fit of the geodesic circles
//! ([`quadric`]), the shape index and curvedness ([`shape_index`]), the symmetry distance
//! ([`symmetry`]) and the assembled [`graspdb_schema::PatchDescriptor`] ([`patch`]).

pub mod patch;
pub mod quadric;
pub mod shape_index;
pub mod symmetry;

pub use patch::{
    describe_patch, describe_patch_in, describe_samples, describe_samples_with, DescribedPatch,
    DescriptorError, DescriptorParams, PatchScratch,
};
