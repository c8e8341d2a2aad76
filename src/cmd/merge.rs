//! `graspdb merge`: combine shard stores built with `build --shard I/N`.

use crate::out::outln;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Store directory to write the merged generation into (created if missing).
    #[arg(long)]
    into: PathBuf,
    /// Shard store directories.
    #[arg(required = true, num_args = 1..)]
    shards: Vec<PathBuf>,
    /// Print JSON: {"into", "generation", "shards", "objects", "records"}.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let r = graspdb_store::merge(&a.into, &a.shards)?;
    if a.json {
        crate::out::print_json(&serde_json::json!({
            "into": a.into.display().to_string(),
            "generation": r.generation,
            "shards": r.shards,
            "objects": r.objects,
            "records": r.records,
        }))?;
        return Ok(ExitCode::SUCCESS);
    }
    outln!(
        "merged {} shards into {} generation {}: {} objects, {} records",
        r.shards,
        a.into.display(),
        r.generation,
        r.objects,
        r.records
    )?;
    Ok(ExitCode::SUCCESS)
}
