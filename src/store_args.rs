//! `--store DIR` of the commands that read a store (`list`, `verify`, `query`, `serve`): one
//! definition, flattened into each, so the flag reads the same in every `--help`. `build`
//! and `merge` write stores and say so in their own flags.

use std::path::PathBuf;

/// `--store DIR`: a store to read.
#[derive(clap::Args, Debug, Clone)]
pub struct StoreDir {
    /// The store directory, as `graspdb build --store` made it (only read).
    #[arg(long = "store", value_name = "DIR")]
    pub dir: PathBuf,
}
