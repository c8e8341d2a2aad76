//! One module per subcommand: its flags (`Args`) and its `run`.

pub mod bench;
pub mod build;
pub mod export;
pub mod hand_import;
pub mod hand_mesh;
pub mod inspect;
pub mod list;
pub mod matching;
pub mod merge;
pub mod plan;
pub mod quality;
pub mod query;
pub mod render;
pub mod serve;
pub mod verify;
