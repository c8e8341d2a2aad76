//! The one command-line grammar, shown at the end of every command's `--help`.

/// Appended to `--help` of every command (`after_help`).
pub const GRAMMAR_HELP: &str = "Grammar shared by every command:
  --hand FILE|NAME   a hand file (TOML), a hand stored in the store, or a built-in hand (sah);
                     NAME is also looked up as data/hands/NAME.toml
  -k N, --top N      the N best, in rank order
  rank               one order everywhere (the query index's): stable first, then ε
                     descending, then Ds ascending
  angles             radians, unless the flag name ends in -deg (--max-angle-deg)
  --json             machine-readable output on every command that prints results
  names              an unknown object, hand or preshape is refused with the valid names";
