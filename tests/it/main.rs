//! The `graspdb` binary's integration tests, in one binary: each module runs the real CLI (and
//! the real server and clients) on stores and inputs it makes.

mod common;

mod bad_input_messages;
mod build_bad_inputs;
mod build_budgets;
mod build_cli;
mod build_kill9;
mod c_clients;
mod cli_grammar;
mod damaged_record_cli;
mod dependency_rule;
mod export_cli;
mod inspect_cli;
mod list_merge_cli;
mod mesh_unit_flags;
mod paper_section_vi;
mod plan_cli;
mod plan_parallel_jaw;
mod python_client;
mod quality_cli;
mod query_json;
mod query_moveit;
mod query_penetration;
mod render_cli;
mod self_collision;
mod service_robustness;
mod shard_merge;
mod slurm_array;
mod store_faults;
