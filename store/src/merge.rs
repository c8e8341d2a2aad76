//! Merging shard stores (`graspdb build --shard I/N` on several machines, then `graspdb merge`).
//!
//! Shards partition objects, so per-object records never overlap; hands and hand patches are
//! built by every shard and must agree byte for byte, as must the build parameters. The merged
//! generation is started empty and holds exactly the union of the shards' current generations,
//! so it equals the store a single unsharded build of the same inputs makes (same keys, same
//! payload bytes; only the build metadata's timings differ).

use crate::reader::Store;
use crate::trees;
use crate::writer::StoreWriter;
use crate::StoreError;
use graspdb_schema::store_records::StageTiming;
use graspdb_schema::{keys, BuildMetadata, SCHEMA_VERSION};
use std::path::{Path, PathBuf};

/// What a merge did.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeReport {
    pub generation: u64,
    pub shards: usize,
    pub objects: usize,
    pub records: usize,
}

fn now_unix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Merges the current generations of `shards` into a new generation of `into`.
pub fn merge(into: &Path, shards: &[PathBuf]) -> Result<MergeReport, StoreError> {
    let mut stores = Vec::with_capacity(shards.len());
    for s in shards {
        stores.push(Store::open_all(s)?);
    }
    let Some(first) = stores.first() else {
        return Err(StoreError::Merge {
            path: into.to_path_buf(),
            reason: "no shard stores given".to_string(),
        });
    };
    let params = first.metadata()?.parameters;
    let mut meta = BuildMetadata {
        schema_version: SCHEMA_VERSION,
        builder_version: first.metadata()?.builder_version,
        parameters: params.clone(),
        hands: Vec::new(),
        shard: None,
        started_unix: u64::MAX,
        finished_unix: now_unix(),
        wall_seconds: 0.0,
        stages: Vec::new(),
        units_built: 0,
        units_skipped: 0,
        failed: Vec::new(),
    };
    let writer = StoreWriter::begin_empty(into)?;
    let mut records = 0;
    for (store, path) in stores.iter().zip(shards) {
        let m = store.metadata()?;
        if m.parameters != params {
            return Err(StoreError::Merge {
                path: path.clone(),
                reason: format!(
                    "built with other parameters than {} (shards must share one parameter set)",
                    shards[0].display()
                ),
            });
        }
        for (hand, preshapes) in m.hands {
            match meta.hands.iter_mut().find(|(h, _)| *h == hand) {
                Some((_, ps)) => {
                    for p in preshapes {
                        if !ps.contains(&p) {
                            ps.push(p);
                        }
                    }
                }
                None => meta.hands.push((hand, preshapes)),
            }
        }
        meta.started_unix = meta.started_unix.min(m.started_unix);
        meta.wall_seconds = meta.wall_seconds.max(m.wall_seconds);
        meta.units_built += m.units_built;
        meta.units_skipped += m.units_skipped;
        meta.failed.extend(m.failed);
        for st in m.stages {
            match meta.stages.iter_mut().find(|s| s.stage == st.stage) {
                Some(s) => {
                    s.seconds += st.seconds;
                    s.items += st.items;
                }
                None => meta.stages.push(StageTiming { ..st }),
            }
        }
        for (name, tree) in store.content()? {
            let Some(&tname) = trees::ALL.iter().find(|t| **t == name) else {
                continue;
            };
            for (k, payload) in tree {
                let framed = crate::record::frame(tname, &k, SCHEMA_VERSION, &payload);
                if let Some(existing) = writer.get_raw(tname, &k)? {
                    if existing.as_ref() != framed.as_slice() {
                        return Err(StoreError::Merge {
                            path: path.clone(),
                            reason: format!(
                                "tree `{tname}` key {} differs from another shard's (an object in two shards, or hands built differently)",
                                keys::display(&k)
                            ),
                        });
                    }
                    continue;
                }
                writer.insert_raw(tname, &k, &framed)?;
                records += 1;
            }
        }
    }
    meta.failed.sort();
    meta.failed.dedup();
    if meta.started_unix == u64::MAX {
        meta.started_unix = meta.finished_unix;
    }
    let objects = writer.object_names()?.len();
    let generation = writer.commit(&meta)?;
    Ok(MergeReport {
        generation,
        shards: shards.len(),
        objects,
        records,
    })
}
