//! Helpers shared by the CLI tests. Each file is one kind of fixture or independent check.

pub mod cli;
pub mod grasp_checks;
pub mod json_close;
pub mod penetration;
pub mod realbuild;
pub mod served_store;
pub mod test_store;
