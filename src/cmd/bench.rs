//! `graspdb bench ...` (unfinished).

use std::process::ExitCode;

#[derive(clap::Subcommand)]
pub enum BenchCommand {
    /// Latency of the iceoryx2 service against a Unix-socket baseline, side by side.
    Query(QueryArgs),
}

#[derive(clap::Args)]
pub struct QueryArgs {}

pub fn run(cmd: BenchCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        BenchCommand::Query(_) => anyhow::bail!("`graspdb bench query` is not finished yet"),
    }
}
