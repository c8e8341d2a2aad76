//! Progress: an `indicatif` bar on a terminal, plain log lines (stderr) otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Reports units of work as they finish.
#[derive(Debug)]
pub enum Progress {
    Bar(ProgressBar),
    Lines { total: u64 },
    Quiet,
}

impl Progress {
    /// A bar when stderr is a terminal, else one line per finished item.
    pub fn auto(total: u64) -> Progress {
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} objects  {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            Progress::Bar(bar)
        } else {
            Progress::Lines { total }
        }
    }

    /// One object finished.
    pub fn object_done(&self, done: u64, name: &str, what: &str) {
        match self {
            Progress::Bar(b) => {
                b.set_message(format!("{name}: {what}"));
                b.inc(1);
            }
            Progress::Lines { total } => {
                eprintln!("graspdb build: [{done}/{total}] {name}: {what}")
            }
            Progress::Quiet => {}
        }
    }

    pub fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}
