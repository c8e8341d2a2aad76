//! The CLI's build progress: an `indicatif` bar on a terminal, plain log lines (stderr)
//! otherwise. The driver (`graspdb_app::build`) only calls the [`Progress`] trait.

use graspdb_app::build::progress::Progress;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// A bar when stderr is a terminal, else one line per finished object.
#[derive(Debug, Default)]
pub struct TerminalProgress {
    bar: OnceLock<Option<ProgressBar>>,
    total: AtomicU64,
}

impl Progress for TerminalProgress {
    fn start(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        let _ = self.bar.set(std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} objects  {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        }));
    }

    fn object_done(&self, done: u64, name: &str, what: &str) {
        match self.bar.get() {
            Some(Some(b)) => {
                b.set_message(format!("{name}: {what}"));
                b.inc(1);
            }
            _ => {
                let total = self.total.load(Ordering::Relaxed);
                eprintln!("graspdb build: [{done}/{total}] {name}: {what}");
            }
        }
    }

    fn finish(&self) {
        if let Some(Some(b)) = self.bar.get() {
            b.finish_and_clear();
        }
    }
}
