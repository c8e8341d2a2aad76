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
    /// Print JSON: {"into", "generation", "store_id", "shards", "objects", "records", "missing"}.
    #[arg(long)]
    json: bool,
    /// Merge even when shards of `0..N` are missing (they are named).
    #[arg(long)]
    allow_partial: bool,
}

pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let r = graspdb_store::merge_with(
        &a.into,
        &a.shards,
        graspdb_store::MergeOptions {
            allow_partial: a.allow_partial,
        },
    )?;
    if !r.missing.is_empty() {
        let names: Vec<String> = r.missing.iter().map(u32::to_string).collect();
        eprintln!(
            "graspdb merge: warning: partial merge, shard index(es) {} missing",
            names.join(", ")
        );
    }
    if a.json {
        crate::out::print_json(&serde_json::json!({
            "into": a.into.display().to_string(),
            "generation": r.generation,
            "store_id": r.store_id.to_string(),
            "shards": r.shards,
            "objects": r.objects,
            "records": r.records,
            "missing": r.missing,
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
