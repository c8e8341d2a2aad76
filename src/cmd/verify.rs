//! `graspdb verify`: checks every generation and record of a store and says what is intact.

use crate::out::{outln, print_json};
use crate::store_args::StoreDir;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    store: StoreDir,
    /// Print JSON: {"store","current","current_problem","store_id","generations":[{"generation",
    /// "file","status":"intact"|"damaged"|"unreadable","records","store_id","damaged":[{"tree",
    /// "key","reason"}],"notes"}],"serving","serving_note","intact"}.
    #[arg(long)]
    json: bool,
}

/// Exit status 0 when everything is intact, 1 when anything is damaged or missing.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let r = graspdb_store::verify::verify_store(&a.store.dir)?;
    if a.json {
        print_json(&r)?;
    } else {
        match (r.current, &r.current_problem) {
            // Every problem names CURRENT itself ("CURRENT is missing", "bad store pointer
            // DIR/CURRENT: ..."); a "CURRENT: " label in front said it twice.
            (_, Some(p)) => outln!("{p}")?,
            (Some(c), None) => outln!("CURRENT: generation {c}")?,
            (None, None) => {}
        }
        if let Some(id) = &r.store_id {
            outln!("store id: {id}")?;
        }
        for g in &r.generations {
            outln!(
                "generation {}: {} ({} records) {}",
                g.generation,
                g.status,
                g.records,
                g.file
            )?;
            for d in &g.damaged {
                outln!("  damaged: tree `{}` key {}: {}", d.tree, d.key, d.reason)?;
            }
            for n in &g.notes {
                outln!("  {n}")?;
            }
        }
        match r.serving {
            Some(s) => outln!("readers serve generation {s}")?,
            None => outln!("readers serve nothing")?,
        }
        if let Some(n) = &r.serving_note {
            outln!("  {n}")?;
        }
        outln!("{}", if r.intact { "intact" } else { "NOT intact" })?;
    }
    Ok(if r.intact {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
