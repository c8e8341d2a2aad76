//! `graspdb verify`: every generation and record of a store, checked, and what readers serve.

use crate::gen_file::{self, GenFile};
use crate::generation;
use crate::reader;
use crate::StoreError;
use serde::Serialize;
use std::path::Path;

/// The state of one generation file.
#[derive(Debug, Clone, Serialize)]
pub struct GenerationReport {
    pub generation: u64,
    pub file: String,
    /// `"intact"`, `"damaged"` (some records fail their checksum) or `"unreadable"`.
    pub status: &'static str,
    pub records: u64,
    pub store_id: Option<String>,
    pub damaged: Vec<gen_file::DamagedRecord>,
    /// Why the file cannot be read at all, or which damaged header/index copy was replaced.
    pub notes: Vec<String>,
}

/// What `verify` found.
#[derive(Debug, Clone, Serialize)]
pub struct VerifyReport {
    pub store: String,
    /// The generation `CURRENT` names, when it parses.
    pub current: Option<u64>,
    pub current_problem: Option<String>,
    pub store_id: Option<String>,
    pub generations: Vec<GenerationReport>,
    /// The generation readers serve, and why when it is not the one `CURRENT` names.
    pub serving: Option<u64>,
    pub serving_note: Option<String>,
    /// Whether CURRENT and every generation file are intact.
    pub intact: bool,
}

/// Checks every generation and record of the store at `dir` (reads only).
pub fn verify_store(dir: &Path) -> Result<VerifyReport, StoreError> {
    let (current, mut current_problem, store_id) = match generation::read_pointer(dir) {
        Ok(Some(p)) => (Some(p.generation), None, Some(p.store_id.to_string())),
        Ok(None) => (None, Some("CURRENT is missing".to_string()), None),
        Err(e @ StoreError::BadPointer { .. }) => (None, Some(e.to_string()), None),
        Err(e) => return Err(e),
    };
    let mut generations = Vec::new();
    for g in generation::list_generations(dir)? {
        let path = gen_file::file_path(dir, g);
        let r = match GenFile::read(&path) {
            Ok(f) => GenerationReport {
                generation: g,
                file: path.display().to_string(),
                status: if f.intact() { "intact" } else { "damaged" },
                records: f.header.records,
                store_id: Some(f.header.store_id.to_string()),
                damaged: f.damaged.clone(),
                notes: f.repaired_copies.clone(),
            },
            Err(e) => GenerationReport {
                generation: g,
                file: path.display().to_string(),
                status: "unreadable",
                records: 0,
                store_id: None,
                damaged: Vec::new(),
                notes: vec![e.to_string()],
            },
        };
        generations.push(r);
    }
    if let Some(c) = current {
        if !generations.iter().any(|r| r.generation == c) {
            current_problem = Some(format!("CURRENT names generation {c}, which has no file"));
        }
    }
    let (serving, serving_note) = match reader::choose(dir) {
        Ok((f, note)) => (Some(f.generation()), note),
        Err(e) => (None, Some(e.to_string())),
    };
    let intact = current_problem.is_none()
        && !generations.is_empty()
        && generations
            .iter()
            .all(|g| g.status == "intact" && g.notes.is_empty());
    Ok(VerifyReport {
        store: dir.display().to_string(),
        current,
        current_problem,
        store_id,
        generations,
        serving,
        serving_note,
        intact,
    })
}
