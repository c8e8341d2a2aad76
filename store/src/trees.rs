//! The sled trees of a generation and how they are keyed (keys: [`crate::keys`]).
//!
//! | tree | key | value |
//! |---|---|---|
//! | `hands` | `(hand)` | [`HandModel`](graspdb_schema::HandModel) |
//! | `hand_patches` | `(hand, preshape)` | [`HandPatchRecord`](graspdb_schema::store_records::HandPatchRecord) |
//! | `objects` | `(object)` | [`ObjectRecord`](graspdb_schema::ObjectRecord) |
//! | `object_meshes` | `(object)` | [`StoredMesh`](graspdb_schema::StoredMesh) |
//! | `object_patches` | `(object, sample u32)` | [`PatchDescriptor`](graspdb_schema::PatchDescriptor) |
//! | `placements` | `(object, hand, preshape)` | [`PlacementList`](graspdb_schema::store_records::PlacementList) |
//! | `grasps` | `(object, hand, preshape)` | [`GraspSet`](graspdb_schema::store_records::GraspSet) |
//! | `build` | `("metadata")` | [`BuildMetadata`](graspdb_schema::BuildMetadata) |
//!
//! Every value is a checksummed record ([`crate::record`]). The generation number, schema
//! version and store identity are in the generation file's header ([`crate::gen_file`]).
//! The order of [`ALL`] is part of the file format (a tree's id is its position).

use sled::IVec;

pub const HANDS: &str = "hands";
pub const HAND_PATCHES: &str = "hand_patches";
pub const OBJECTS: &str = "objects";
pub const OBJECT_MESHES: &str = "object_meshes";
pub const OBJECT_PATCHES: &str = "object_patches";
pub const PLACEMENTS: &str = "placements";
pub const GRASPS: &str = "grasps";
pub const BUILD: &str = "build";

/// Every tree, in a fixed order.
pub const ALL: [&str; 8] = [
    HANDS,
    HAND_PATCHES,
    OBJECTS,
    OBJECT_MESHES,
    OBJECT_PATCHES,
    PLACEMENTS,
    GRASPS,
    BUILD,
];

/// Trees whose records are per object (an object's shard owns them).
pub const PER_OBJECT: [&str; 5] = [OBJECTS, OBJECT_MESHES, OBJECT_PATCHES, PLACEMENTS, GRASPS];

pub(crate) const KEY_METADATA: &str = "metadata";

pub(crate) fn build_key(name: &str) -> IVec {
    IVec::from(crate::keys::name(name))
}
