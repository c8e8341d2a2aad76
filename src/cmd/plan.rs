//! `graspdb plan` (unfinished).

use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`graspdb plan` is not finished yet")
}
