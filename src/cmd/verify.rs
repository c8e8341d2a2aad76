//! `graspdb verify`: checks every generation and record of a store and says what is intact.

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {
    /// Store directory.
    #[arg(long)]
    store: PathBuf,
    /// Print JSON: {"store","current","current_problem","store_id","generations":[{"generation",
    /// "file","status":"intact"|"damaged"|"unreadable","records","store_id","damaged":[{"tree",
    /// "key","reason"}],"notes"}],"serving","serving_note","intact"}.
    #[arg(long)]
    json: bool,
}

/// Exit status 0 when everything is intact, 1 when anything is damaged or missing.
pub fn run(a: Args) -> anyhow::Result<ExitCode> {
    let r = graspdb_store::verify::verify_store(&a.store)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        match (r.current, &r.current_problem) {
            (_, Some(p)) => println!("CURRENT: {p}"),
            (Some(c), None) => println!("CURRENT: generation {c}"),
            (None, None) => {}
        }
        if let Some(id) = &r.store_id {
            println!("store id: {id}");
        }
        for g in &r.generations {
            println!(
                "generation {}: {} ({} records) {}",
                g.generation, g.status, g.records, g.file
            );
            for d in &g.damaged {
                println!("  damaged: tree `{}` key {}: {}", d.tree, d.key, d.reason);
            }
            for n in &g.notes {
                println!("  {n}");
            }
        }
        match r.serving {
            Some(s) => println!("readers serve generation {s}"),
            None => println!("readers serve nothing"),
        }
        if let Some(n) = &r.serving_note {
            println!("  {n}");
        }
        println!("{}", if r.intact { "intact" } else { "NOT intact" });
    }
    Ok(if r.intact {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}
