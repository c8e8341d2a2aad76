//! [`StoreWriter`]: builds the next generation and publishes it.
//!
//! [`StoreWriter::begin`] takes the store's writer lock, removes leftovers of killed builds
//! (the working sled database, unpublished generation files), creates a fresh working sled
//! database `work/` and seeds it from the published generations ([`crate::seed`]): the newest
//! one readers would serve, checked record by record; a damaged record is taken from an older
//! intact generation where that object is provably unchanged, else it is left for this build
//! to rebuild, and [`StoreWriter::commit`] refuses to publish while one is missing. The
//! builder then overwrites what changed and calls [`StoreWriter::commit`], which writes the
//! generation file (temp, fsync, rename, fsync dir), reads it back and verifies it, and only
//! then switches `CURRENT` and prunes. A build killed or failing at any moment before the
//! switch leaves `CURRENT` and every published file as they were.

use crate::gen_file::{self, GenFile};
use crate::generation::{self, Pointer, WriterLock};
use crate::identity::StoreId;
use crate::keys;
use crate::record;
use crate::seed::{self, Unit};
use crate::trees::{self, build_key};
use crate::StoreError;
use graspdb_schema::store_records::{GraspSet, HandPatchRecord, PlacementList};
use graspdb_schema::{
    BuildMetadata, HandModel, HandPlacement, ObjectRecord, PatchDescriptor, StoredMesh,
    SCHEMA_VERSION,
};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Generations kept by default when pruning (the new one and the newest intact one before it).
pub const DEFAULT_KEEP: usize = 2;

/// Writes one new generation of a store.
pub struct StoreWriter {
    dir: PathBuf,
    path: PathBuf,
    generation: u64,
    previous: Option<u64>,
    previous_metadata: Option<BuildMetadata>,
    dropped_corrupt: usize,
    unrecovered: Vec<Unit>,
    store_id: StoreId,
    keep: usize,
    db: sled::Db,
    trees: BTreeMap<&'static str, sled::Tree>,
    _lock: WriterLock,
}

impl std::fmt::Debug for StoreWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StoreWriter")
            .field("path", &self.path)
            .field("previous", &self.previous)
            .finish()
    }
}

impl StoreWriter {
    /// Starts a new generation in `dir` (created if missing), seeded from the published ones.
    pub fn begin(dir: &Path) -> Result<StoreWriter, StoreError> {
        StoreWriter::begin_with(dir, true)
    }

    /// Starts a new, empty generation in `dir` (the store keeps its identity, if it has one).
    pub fn begin_empty(dir: &Path) -> Result<StoreWriter, StoreError> {
        StoreWriter::begin_with(dir, false)
    }

    fn begin_with(dir: &Path, seed: bool) -> Result<StoreWriter, StoreError> {
        generation::store_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| StoreError::io(dir, e))?;
        let lock = WriterLock::acquire(dir)?;
        if generation::has_old_layout(dir) && generation::list_generations(dir)?.is_empty() {
            return Err(StoreError::OldLayout {
                path: dir.to_path_buf(),
            });
        }
        let pointer = match generation::read_pointer(dir) {
            Ok(p) => p,
            Err(StoreError::BadPointer { path, reason }) => {
                tracing::warn!("ignoring a damaged pointer {}: {reason}", path.display());
                None
            }
            Err(e) => return Err(e),
        };
        if let Some(p) = &pointer {
            p.check_schema(dir)?;
        }
        let removed = generation::remove_unfinished(dir, pointer.map(|p| p.generation))?;
        if !removed.is_empty() {
            tracing::info!(?removed, "removed generations that were never published");
        }
        let plan = seed::plan(dir, seed)?;
        let store_id = pointer
            .map(|p| p.store_id)
            .or(plan.store_id)
            .unwrap_or_else(StoreId::new_random);
        let generation = generation::list_generations(dir)?
            .into_iter()
            .chain(pointer.map(|p| p.generation))
            .max()
            .map_or(1, |g| g + 1);
        let path = generation::work_dir(dir);
        let db = crate::db::open(&path, true)?;
        let mut trees = BTreeMap::new();
        for name in trees::ALL {
            trees.insert(
                name,
                db.open_tree(name).map_err(|e| StoreError::sled(&path, e))?,
            );
        }
        let mut w = StoreWriter {
            dir: dir.to_path_buf(),
            path,
            generation,
            previous: plan.source,
            previous_metadata: None,
            dropped_corrupt: plan.dropped,
            unrecovered: plan.unrecovered.clone(),
            store_id,
            keep: DEFAULT_KEEP,
            db,
            trees,
            _lock: lock,
        };
        for note in &plan.notes {
            tracing::warn!("{}: {note}", dir.display());
        }
        if let Some(m) = &plan.metadata {
            let key = build_key(trees::KEY_METADATA);
            match record::decode::<BuildMetadata>(trees::BUILD, &key, m, &w.path) {
                Ok(m) => w.previous_metadata = Some(m),
                Err(e) => tracing::warn!("previous build metadata unreadable: {e}"),
            }
        }
        let mut batches: BTreeMap<&'static str, sled::Batch> = BTreeMap::new();
        for (tree, k, v) in plan.records {
            batches.entry(tree).or_default().insert(k, v);
        }
        for (tree, batch) in batches {
            w.tree(tree)?
                .apply_batch(batch)
                .map_err(|e| StoreError::sled(&w.path, e))?;
        }
        Ok(w)
    }

    /// Number of generations [`commit`](StoreWriter::commit) keeps (at least 1).
    pub fn set_keep(&mut self, keep: usize) {
        self.keep = keep.max(1);
    }

    /// The generation being written.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The generation it was seeded from, if any.
    pub fn previous_generation(&self) -> Option<u64> {
        self.previous
    }

    /// The previous generation's build metadata, when it was seeded from one.
    pub fn previous_metadata(&self) -> Option<&BuildMetadata> {
        self.previous_metadata.as_ref()
    }

    /// Records of the previous generation dropped because they failed verification.
    pub fn dropped_corrupt(&self) -> usize {
        self.dropped_corrupt
    }

    fn tree(&self, name: &'static str) -> Result<&sled::Tree, StoreError> {
        self.trees.get(name).ok_or_else(|| StoreError::Corrupt {
            path: self.path.clone(),
            tree: name.to_string(),
            key: String::new(),
            reason: "tree not opened".to_string(),
        })
    }

    fn put<T: Serialize>(
        &self,
        name: &'static str,
        key: &[u8],
        value: &T,
    ) -> Result<(), StoreError> {
        let bytes = record::encode(name, key, value)?;
        self.tree(name)?
            .insert(key, bytes)
            .map_err(|e| StoreError::sled(&self.path, e))?;
        Ok(())
    }

    /// Reads a record of the generation being written. A damaged record reads as absent (and is
    /// logged), so the builder recomputes it rather than failing.
    fn get<T: DeserializeOwned>(
        &self,
        name: &'static str,
        key: &[u8],
    ) -> Result<Option<T>, StoreError> {
        let Some(v) = self
            .tree(name)?
            .get(key)
            .map_err(|e| StoreError::sled(&self.path, e))?
        else {
            return Ok(None);
        };
        match record::decode(name, key, &v, &self.path) {
            Ok(t) => Ok(Some(t)),
            Err(e @ StoreError::Corrupt { .. }) => {
                tracing::warn!("{e}; recomputing it");
                Ok(None)
            }
            Err(e) => Err(e),
        }
    }

    fn remove_prefix(&self, name: &'static str, prefix: &[u8]) -> Result<(), StoreError> {
        let tree = self.tree(name)?;
        let mut batch = sled::Batch::default();
        for k in tree.scan_prefix(prefix).keys() {
            batch.remove(k.map_err(|e| StoreError::sled(&self.path, e))?);
        }
        tree.apply_batch(batch)
            .map_err(|e| StoreError::sled(&self.path, e))
    }

    /// Stores a hand model.
    pub fn put_hand(&self, hand: &HandModel) -> Result<(), StoreError> {
        self.put(trees::HANDS, &keys::name(&hand.name), hand)
    }

    /// A stored hand model.
    pub fn hand(&self, name: &str) -> Result<Option<HandModel>, StoreError> {
        self.get(trees::HANDS, &keys::name(name))
    }

    /// Stores the hand patch of one (hand, preshape).
    pub fn put_hand_patch(&self, patch: &HandPatchRecord) -> Result<(), StoreError> {
        self.put(
            trees::HAND_PATCHES,
            &keys::hand_preshape(&patch.hand, &patch.preshape),
            patch,
        )
    }

    /// A stored hand patch.
    pub fn hand_patch(
        &self,
        hand: &str,
        preshape: &str,
    ) -> Result<Option<HandPatchRecord>, StoreError> {
        self.get(trees::HAND_PATCHES, &keys::hand_preshape(hand, preshape))
    }

    /// Stores an object: its record, welded mesh and patch descriptors (replacing all earlier
    /// descriptors of that name).
    pub fn put_object(
        &self,
        object: &ObjectRecord,
        mesh: &StoredMesh,
        descriptors: &[PatchDescriptor],
    ) -> Result<(), StoreError> {
        let name = object.name.as_str();
        self.remove_prefix(trees::OBJECT_PATCHES, &keys::name(name))?;
        let tree = self.tree(trees::OBJECT_PATCHES)?;
        let mut batch = sled::Batch::default();
        for (i, d) in descriptors.iter().enumerate() {
            let key = keys::object_sample(name, i as u32);
            batch.insert(key.clone(), record::encode(trees::OBJECT_PATCHES, &key, d)?);
        }
        tree.apply_batch(batch)
            .map_err(|e| StoreError::sled(&self.path, e))?;
        self.put(trees::OBJECT_MESHES, &keys::name(name), mesh)?;
        // The object record last: its presence means the rest is there.
        self.put(trees::OBJECTS, &keys::name(name), object)
    }

    /// A stored object record.
    pub fn object(&self, name: &str) -> Result<Option<ObjectRecord>, StoreError> {
        self.get(trees::OBJECTS, &keys::name(name))
    }

    /// A stored object mesh.
    pub fn object_mesh(&self, name: &str) -> Result<Option<StoredMesh>, StoreError> {
        self.get(trees::OBJECT_MESHES, &keys::name(name))
    }

    /// The stored patch descriptors of an object, in sample order. `None` when any is missing
    /// or damaged (the count must match the object record's `descriptors`).
    pub fn object_patches(&self, name: &str) -> Result<Option<Vec<PatchDescriptor>>, StoreError> {
        let Some(obj) = self.object(name)? else {
            return Ok(None);
        };
        let tree = self.tree(trees::OBJECT_PATCHES)?;
        let mut out = Vec::with_capacity(obj.descriptors as usize);
        for kv in tree.scan_prefix(keys::name(name)) {
            let (k, v) = kv.map_err(|e| StoreError::sled(&self.path, e))?;
            match record::decode(trees::OBJECT_PATCHES, &k, &v, &self.path) {
                Ok(d) => out.push(d),
                Err(StoreError::Corrupt { .. }) => return Ok(None),
                Err(e) => return Err(e),
            }
        }
        Ok((out.len() == obj.descriptors as usize).then_some(out))
    }

    /// Stores what one (object, hand, preshape) produced: its placements and its grasps.
    pub fn put_results(
        &self,
        set: &GraspSet,
        placements: &[HandPlacement],
    ) -> Result<(), StoreError> {
        let key = keys::object_hand_preshape(&set.object, &set.hand, &set.preshape);
        self.put(
            trees::PLACEMENTS,
            &key,
            &PlacementList {
                placements: placements.to_vec(),
                input_hash: set.input_hash,
            },
        )?;
        self.put(trees::GRASPS, &key, set)
    }

    /// The input hash of the stored results of one (object, hand, preshape), when both its
    /// placements and grasps are present and intact.
    pub fn results_hash(
        &self,
        object: &str,
        hand: &str,
        preshape: &str,
    ) -> Result<Option<u64>, StoreError> {
        let key = keys::object_hand_preshape(object, hand, preshape);
        let set: Option<GraspSet> = self.get(trees::GRASPS, &key)?;
        let pl: Option<PlacementList> = self.get(trees::PLACEMENTS, &key)?;
        Ok(match (set, pl) {
            (Some(s), Some(p)) if s.input_hash == p.input_hash => Some(s.input_hash),
            _ => None,
        })
    }

    /// Names of every stored object.
    pub fn object_names(&self) -> Result<Vec<String>, StoreError> {
        let mut out = Vec::new();
        for k in self.tree(trees::OBJECTS)?.iter().keys() {
            let k = k.map_err(|e| StoreError::sled(&self.path, e))?;
            if let Ok(parts) = keys::decode(&k) {
                if let Some(keys::OwnedKeyPart::Str(s)) = parts.into_iter().next() {
                    out.push(s);
                }
            }
        }
        Ok(out)
    }

    /// Removes an object and everything computed for it.
    pub fn remove_object(&self, name: &str) -> Result<(), StoreError> {
        let prefix = keys::name(name);
        for t in trees::PER_OBJECT {
            self.remove_prefix(t, &prefix)?;
        }
        Ok(())
    }

    /// Copies raw records (already framed and verified by the caller's source) into this
    /// generation; used by merge. Returns the number of records copied.
    pub(crate) fn insert_raw(
        &self,
        name: &'static str,
        key: &[u8],
        value: &[u8],
    ) -> Result<(), StoreError> {
        self.tree(name)?
            .insert(key, value)
            .map_err(|e| StoreError::sled(&self.path, e))?;
        Ok(())
    }

    pub(crate) fn get_raw(
        &self,
        name: &'static str,
        key: &[u8],
    ) -> Result<Option<sled::IVec>, StoreError> {
        self.tree(name)?
            .get(key)
            .map_err(|e| StoreError::sled(&self.path, e))
    }

    /// Damaged objects and hands this build must rebuild before [`commit`](Self::commit)
    /// publishes (no intact generation holds them).
    pub fn unrecovered(&self) -> &[Unit] {
        &self.unrecovered
    }

    /// The store's identity.
    pub fn store_id(&self) -> StoreId {
        self.store_id
    }

    fn check_unrecovered(&self) -> Result<(), StoreError> {
        let mut missing = Vec::new();
        for u in &self.unrecovered {
            let present = match u {
                Unit::Object(n) => self.get_raw(trees::OBJECTS, &keys::name(n))?.is_some(),
                Unit::Hand(n) => self.get_raw(trees::HANDS, &keys::name(n))?.is_some(),
                Unit::Build => true,
            };
            if !present {
                missing.push(u.to_string());
            }
        }
        if missing.is_empty() {
            Ok(())
        } else {
            Err(StoreError::Unrecovered {
                path: self.dir.clone(),
                what: missing.join(", "),
            })
        }
    }

    /// Writes `metadata` and publishes the generation: writes its file (temp, fsync, rename,
    /// fsync dir), reads it back and verifies every record, switches `CURRENT` to it, and
    /// prunes old generations (never the newest intact one before this one is verified).
    /// On any error nothing readers see has changed. Returns the new generation number.
    pub fn commit(self, metadata: &BuildMetadata) -> Result<u64, StoreError> {
        let result = self.publish(metadata);
        // The lock, in what is left of `self`, stays held until the old generations are pruned.
        let _ = remove_work(self.db, self.trees, &self.path);
        result?;
        let pruned = generation::prune(&self.dir, self.generation, self.keep)?;
        if !pruned.is_empty() {
            tracing::info!(?pruned, "pruned old generations");
        }
        Ok(self.generation)
    }

    fn publish(&self, metadata: &BuildMetadata) -> Result<(), StoreError> {
        self.check_unrecovered()?;
        self.put(trees::BUILD, &build_key(trees::KEY_METADATA), metadata)?;
        let mut count = 0u64;
        let records = trees::ALL.iter().flat_map(|&name| {
            let tree = self.trees.get(name).cloned();
            tree.into_iter().flat_map(move |t| {
                t.iter().map(move |kv| {
                    kv.map(|(k, v)| (name, k.to_vec(), v.to_vec()))
                        .map_err(|e| StoreError::sled(&self.path, e))
                })
            })
        });
        let records = records.inspect(|_| count += 1);
        let file = gen_file::write(&self.dir, self.generation, self.store_id, records)?;
        let remove_file = || {
            let _ = std::fs::remove_file(&file);
        };
        match GenFile::read(&file) {
            Ok(f)
                if f.intact() && f.generation() == self.generation && f.header.records == count => {
            }
            Ok(f) => {
                remove_file();
                return Err(StoreError::Unreadable {
                    path: file.clone(),
                    reason: format!(
                        "read back after writing: {} damaged of {} records (expected {count})",
                        f.damaged.len(),
                        f.header.records
                    ),
                });
            }
            Err(e) => {
                remove_file();
                return Err(e);
            }
        }
        let pointer = Pointer {
            generation: self.generation,
            schema: SCHEMA_VERSION,
            store_id: self.store_id,
        };
        if let Err(e) = generation::write_pointer(&self.dir, pointer) {
            // Unpublished: remove the file unless the rename went through.
            if generation::read_pointer(&self.dir)
                .ok()
                .flatten()
                .is_none_or(|p| p.generation != self.generation)
            {
                remove_file();
            }
            return Err(e);
        }
        Ok(())
    }

    /// Abandons the generation: removes the working database. `CURRENT` is untouched.
    pub fn abort(self) -> Result<(), StoreError> {
        remove_work(self.db, self.trees, &self.path)
    }
}

/// Closes the working sled database (its trees first, so sled flushes and lets go of the
/// files) and removes its directory.
fn remove_work(
    db: sled::Db,
    trees: BTreeMap<&'static str, sled::Tree>,
    path: &Path,
) -> Result<(), StoreError> {
    drop(trees);
    drop(db);
    std::fs::remove_dir_all(path).map_err(|e| StoreError::io(path, e))
}
