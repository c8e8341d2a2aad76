//! `graspdb`: build a database of enveloping grasps, and serve and inspect it.
//!
//! This binary is thin: each subcommand parses its flags and calls the library crates.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use std::process::ExitCode;

mod cmd;
mod grammar;
mod mesh_args;
mod out;
mod progress;
mod selection;
mod store_args;
mod table;

/// A database of enveloping grasps for multi-fingered robot hands (Li, Saut et al. 2011),
/// built offline and served over iceoryx2 shared memory.
#[derive(Parser)]
#[command(name = "graspdb", version, about, long_about = None)]
struct Cli {
    /// Log filter, as for RUST_LOG (for example `info` or `graspdb_builder=debug`).
    #[arg(long, global = true, default_value = "warn")]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build or update a grasp store from object meshes; unchanged inputs are skipped.
    Build(cmd::build::Args),
    /// List the hands, preshapes, objects, counts and build parameters of a store.
    List(cmd::list::Args),
    /// Ranked grasps for one object, from the store or from the running server.
    Query(cmd::query::Args),
    /// Run the iceoryx2 query server over a store.
    Serve(cmd::serve::Args),
    /// Write the closed hand mesh of one preshape.
    HandMesh(cmd::hand_mesh::Args),
    /// Make a hand file from a URDF or MJCF robot description (fitted superellipsoids).
    HandImport(cmd::hand_import::Args),
    /// Describe one surface patch: geodesic circles, shape index, symmetry distance.
    Inspect(cmd::inspect::Args),
    /// Ranked hand placements for one object, before the final configuration (paper Fig. 6).
    Match(cmd::matching::Args),
    /// The whole pipeline for one object, without a store.
    Plan(cmd::plan::Args),
    /// Ferrari–Canny ε of given contacts.
    Quality(cmd::quality::Args),
    /// Benchmarks against a running store.
    #[command(subcommand)]
    Bench(cmd::bench::BenchCommand),
    /// Merge shard stores built with `build --shard`.
    Merge(cmd::merge::Args),
    /// Write a scene (object, posed hand, contacts) to open in a viewer.
    Export(cmd::export::Args),
    /// Render grasps or placements to a PNG picture.
    Render(cmd::render::Args),
    /// Check every generation and record of a store; say what is intact.
    Verify(cmd::verify::Args),
}

/// Appends the shared grammar ([`grammar::GRAMMAR_HELP`]) to the `--help` of every command.
fn with_grammar(cmd: clap::Command) -> clap::Command {
    let text = match cmd.get_after_help() {
        Some(h) => format!("{h}\n\n{}", grammar::GRAMMAR_HELP),
        None => grammar::GRAMMAR_HELP.to_string(),
    };
    cmd.after_help(text).mut_subcommands(with_grammar)
}

fn main() -> ExitCode {
    let command = Cli::command().mut_subcommands(with_grammar);
    let cli = match Cli::from_arg_matches(&command.get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let filter = tracing_subscriber::EnvFilter::try_new(&cli.log)
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let result = match cli.command {
        Command::Build(a) => cmd::build::run(a),
        Command::List(a) => cmd::list::run(a),
        Command::Query(a) => cmd::query::run(a),
        Command::Serve(a) => cmd::serve::run(a),
        Command::HandMesh(a) => cmd::hand_mesh::run(a),
        Command::HandImport(a) => cmd::hand_import::run(a),
        Command::Inspect(a) => cmd::inspect::run(a),
        Command::Match(a) => cmd::matching::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Quality(a) => cmd::quality::run(a),
        Command::Bench(c) => cmd::bench::run(c),
        Command::Merge(a) => cmd::merge::run(a),
        Command::Export(a) => cmd::export::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Verify(a) => cmd::verify::run(a),
    };
    match result {
        Ok(code) => code,
        // The reader of stdout went away (`| head`): nothing more to say, and no one to say it to.
        Err(e) if out::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("graspdb: error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes joined by ": ", leaving out a cause that the text before it already
/// quotes: many library errors print their `#[source]` in their own message ("FILE: cannot
/// read: No such file or directory"), and `{e:#}` would print it twice.
fn error_text(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}
