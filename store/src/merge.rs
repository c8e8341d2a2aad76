//! Merging shard stores (`graspdb build --shard I/N` on several machines, then `graspdb merge`).
//!
//! Shards partition objects, so per-object records never overlap; hands and hand patches are
//! built by every shard and must agree byte for byte, as must the build parameters and the
//! hands (names and preshapes). Sharded inputs must be `I/N` of one `N`, each `I` of `0..N`
//! exactly once (a missing one is refused unless [`MergeOptions::allow_partial`], and then
//! named in [`MergeReport::missing`]). The target must be empty: merging into a store that
//! holds a generation is refused (it would replace its content). The merged generation holds
//! exactly the union of the shards' current generations, so it equals the store a single
//! unsharded build of the same inputs makes (same keys, same payload bytes; only the build
//! metadata's timings differ).

use crate::keys;
use crate::reader::Store;
use crate::trees;
use crate::writer::StoreWriter;
use crate::StoreError;
use graspdb_schema::store_records::StageTiming;
use graspdb_schema::{BuildMetadata, SCHEMA_VERSION};
use std::path::{Path, PathBuf};

/// What a merge did.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeReport {
    pub generation: u64,
    /// The merged store's identity (a new one: the target was empty).
    pub store_id: crate::StoreId,
    pub shards: usize,
    pub objects: usize,
    pub records: usize,
    /// Shard indices of `0..N` that were not given (only with `allow_partial`).
    pub missing: Vec<u32>,
}

/// How strict a merge is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MergeOptions {
    /// Merge even when some shards of `0..N` are missing (they are named in the report).
    pub allow_partial: bool,
}

fn refuse(path: &Path, reason: String) -> StoreError {
    StoreError::Merge {
        path: path.to_path_buf(),
        reason,
    }
}

/// Checks that the shards' `I/N` cover `0..N` exactly once; returns the missing indices.
fn check_cover(
    metas: &[(PathBuf, BuildMetadata)],
    into: &Path,
    opts: MergeOptions,
) -> Result<Vec<u32>, StoreError> {
    let sharded: Vec<_> = metas.iter().filter(|(_, m)| m.shard.is_some()).collect();
    if sharded.is_empty() {
        return Ok(Vec::new());
    }
    if let Some((p, _)) = metas.iter().find(|(_, m)| m.shard.is_none()) {
        return Err(refuse(
            p,
            "was built without --shard, the others with it: merge shards of one sharded build"
                .into(),
        ));
    }
    let mut seen: std::collections::BTreeMap<u32, &Path> = Default::default();
    let n = sharded[0].1.shard.map_or(0, |s| s.1);
    for (p, m) in &sharded {
        let (i, count) = m.shard.unwrap_or((0, 0));
        if count != n {
            return Err(refuse(
                p,
                format!(
                    "is shard {i}/{count}, but {} is one of {n}",
                    sharded[0].0.display()
                ),
            ));
        }
        if let Some(first) = seen.insert(i, p) {
            return Err(refuse(
                p,
                format!(
                    "is shard {i}/{n}, and so is {} (a shard given twice)",
                    first.display()
                ),
            ));
        }
    }
    let missing: Vec<u32> = (0..n).filter(|i| !seen.contains_key(i)).collect();
    if !missing.is_empty() && !opts.allow_partial {
        let names: Vec<String> = missing.iter().map(|i| format!("{i}/{n}")).collect();
        return Err(refuse(
            into,
            format!(
                "shard(s) {} missing (pass --allow-partial to merge without them)",
                names.join(", ")
            ),
        ));
    }
    Ok(missing)
}

fn now_unix() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Merges the current generations of `shards` into a new generation of `into` (strictly:
/// every shard of `0..N`).
pub fn merge(into: &Path, shards: &[PathBuf]) -> Result<MergeReport, StoreError> {
    merge_with(into, shards, MergeOptions::default())
}

/// [`merge`] with options.
pub fn merge_with(
    into: &Path,
    shards: &[PathBuf],
    opts: MergeOptions,
) -> Result<MergeReport, StoreError> {
    match crate::generation::read_pointer(into) {
        Ok(Some(p)) => {
            return Err(refuse(
                into,
                format!(
                    "already holds a store (generation {}): merge into an empty or new directory, so that no content is replaced",
                    p.generation
                ),
            ))
        }
        Ok(None) | Err(StoreError::NotFound { .. }) => {}
        Err(e) => return Err(e),
    }
    if !crate::generation::list_generations(into)
        .unwrap_or_default()
        .is_empty()
    {
        return Err(refuse(
            into,
            "holds generation files: merge into an empty or new directory".into(),
        ));
    }
    let mut stores = Vec::with_capacity(shards.len());
    let mut metas = Vec::with_capacity(shards.len());
    for s in shards {
        let canon = s.canonicalize().map_err(|e| StoreError::io(s, e))?;
        if into.canonicalize().is_ok_and(|i| i == canon) {
            return Err(refuse(into, "is also given as a shard".into()));
        }
        let store = Store::open_all(s)?;
        if let Some(note) = store.fallback_note() {
            return Err(refuse(
                s,
                format!("is not intact ({note}): repair it with `graspdb build` first"),
            ));
        }
        if let Some((first, _)) = metas
            .iter()
            .find(|(p, _): &&(PathBuf, BuildMetadata)| p.canonicalize().is_ok_and(|c| c == canon))
        {
            return Err(refuse(
                s,
                format!("is given twice (as {})", first.display()),
            ));
        }
        metas.push((s.clone(), store.metadata()?));
        stores.push(store);
    }
    let missing = check_cover(&metas, into, opts)?;
    if let Some((p0, m0)) = metas.first() {
        let hands0: std::collections::BTreeSet<_> = m0.hands.iter().collect();
        for (p, m) in &metas[1..] {
            let hands: std::collections::BTreeSet<_> = m.hands.iter().collect();
            if hands != hands0 {
                return Err(refuse(
                    p,
                    format!(
                        "was built with hands {:?}, {} with {:?}: shards must share their hands and preshapes",
                        m.hands,
                        p0.display(),
                        m0.hands
                    ),
                ));
            }
        }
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
    let sharded = metas.iter().any(|(_, m)| m.shard.is_some());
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
        for (name, tree) in store.verified_payloads()? {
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
                    if crate::trees::PER_OBJECT.contains(&tname) && sharded {
                        return Err(StoreError::Merge {
                            path: path.clone(),
                            reason: format!(
                                "tree `{tname}` key {} is in another shard too (shards must not overlap)",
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
    let store_id = writer.store_id();
    let generation = writer.commit(&meta)?;
    Ok(MergeReport {
        generation,
        store_id,
        shards: shards.len(),
        objects,
        records,
        missing,
    })
}
