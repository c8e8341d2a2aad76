//! The builder's integration tests, in one binary (one link of the geometry stack instead of
//! one per file). Each module is one concern, named `<stage>_<what>` after the code it checks.

mod adjustment_self_collision;
mod adjustment_toy_hand;
mod adjustment_two_joint_finger;
mod budgets;
mod collision_cell_pruning;
mod descriptor_invariance;
mod descriptor_shape;
mod descriptor_shared_meshes;
mod geodesic_cylinder;
mod geodesic_plane;
mod geodesic_sphere;
mod geodesic_unfolding;
mod hand_fitting;
mod hand_import_fit;
mod hand_import_kinematics;
mod hand_kinematics;
mod hand_meshes;
mod hand_model_errors;
mod matching_cylinder;
mod matching_dissimilarity;
mod matching_filters;
mod matching_hand_patch_geometry;
mod matching_hand_surface;
mod matching_invariance;
mod mesh_fuzz;
mod mesh_io;
mod parallel_jaw_cylinder;
mod plan_imported_hands;
mod sampling;
mod scene_glb;
mod scene_ply;
mod scene_render;
mod stability_epsilon;
mod stability_epsilon_linf;
mod stability_plan;
