//! [`Store`]: a read-only view of a published generation.
//!
//! [`Store::open`] reads the generation file that `CURRENT` names
//! ([`crate::gen_file`]) with plain reads and checks every record's checksum; it never
//! creates, renames or changes a file, so it works on a read-only mount and beside a running
//! build. When `CURRENT` is missing or damaged, or names a missing or damaged generation, it
//! falls back to the newest intact generation and says so (a warning, and
//! [`Store::fallback_note`]). Only when no generation is intact does it serve a damaged one,
//! whose damaged records are reported as [`StoreError::Corrupt`] and never served.

use crate::gen_file::{self, GenFile};
use crate::generation;
use crate::identity::StoreId;
use crate::keys;
use crate::record;
use crate::trees::{self, build_key};
use crate::StoreError;
use graspdb_schema::store_records::{GraspSet, HandPatchRecord, PlacementList};
use graspdb_schema::{
    BuildMetadata, Grasp, HandModel, HandPlacement, ObjectRecord, PatchDescriptor, StoredMesh,
    SCHEMA_VERSION,
};
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Which stored hand is the default (see [`default_hand`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DefaultHand {
    /// The first intact hand is the default.
    Intact,
    /// The default is a damaged hand record: refused, never replaced by the next hand.
    Damaged,
    /// No hand record at all.
    Missing,
}

/// The one default-hand rule of every reader (the CLI over a store, the service over its
/// index): the default hand is the first by name over *every* hand record, intact or damaged,
/// given the first intact and the first damaged name of name-sorted lists. A damaged default
/// is refused rather than replaced by the next hand, because grasps of another hand than the
/// usual one would look valid.
pub fn default_hand(first_intact: Option<&str>, first_damaged: Option<&str>) -> DefaultHand {
    match (first_intact, first_damaged) {
        (None, None) => DefaultHand::Missing,
        (Some(_), None) => DefaultHand::Intact,
        (Some(intact), Some(damaged)) if intact < damaged => DefaultHand::Intact,
        (_, Some(_)) => DefaultHand::Damaged,
    }
}

/// Verified payloads by tree name, then key (see [`Store::content`]).
pub type Content = BTreeMap<String, BTreeMap<Vec<u8>, Vec<u8>>>;

/// A grasp record that failed to decode (see [`Store::grasp_sets_checked`]). The names are
/// `None` only when the key itself does not decode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamagedGraspSet {
    pub object: Option<String>,
    pub hand: Option<String>,
    pub preshape: Option<String>,
    /// The decoding error, naming the tree, the key and the generation's path.
    pub reason: String,
}

/// A record keyed by one name (a hand or an object) that failed to decode (see
/// [`Store::hands_checked`], [`Store::objects_checked`]). The name is `None` only when the key
/// itself does not decode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamagedNamed {
    pub name: Option<String>,
    /// The decoding error, naming the tree, the key and the generation's path.
    pub reason: String,
}

/// What a damaged record's name is shown as when its key does not decode either.
pub const UNREADABLE_KEY: &str = "<unreadable key>";

/// A damaged record's name (a [`DamagedNamed::name`] or a [`DamagedGraspSet`] part) for
/// messages: the name, or [`UNREADABLE_KEY`].
pub fn shown_name(name: Option<String>) -> String {
    name.unwrap_or_else(|| UNREADABLE_KEY.into())
}

/// A hand record that failed to decode.
pub type DamagedHand = DamagedNamed;
/// An object record that failed to decode.
pub type DamagedObject = DamagedNamed;

/// A read-only, in-memory view of one published generation.
#[derive(Debug, Clone)]
pub struct Store {
    dir: PathBuf,
    file: Arc<GenFile>,
    note: Option<String>,
}

/// The generation readers serve: the one `CURRENT` names when it is intact, else the newest
/// intact one, else (nothing intact) the first readable one with its damage. The note says
/// why, when it is not simply the one `CURRENT` names.
pub(crate) fn choose(dir: &Path) -> Result<(GenFile, Option<String>), StoreError> {
    choose_by(dir, true)
}

/// What a writer starts from: the same order as [`choose`], but the first generation whose
/// structure is readable, damaged records and all (the writer repairs them record by record;
/// an older intact generation may lack what the newest one added).
pub(crate) fn choose_newest_readable(dir: &Path) -> Result<(GenFile, Option<String>), StoreError> {
    choose_by(dir, false)
}

fn choose_by(dir: &Path, intact_only: bool) -> Result<(GenFile, Option<String>), StoreError> {
    // A writer may publish and prune between our reading CURRENT and the file it names (it
    // keeps the newest few, so this takes two commits within our open): when the pointer
    // moved meanwhile, read again rather than report a fallback.
    let mut attempt = 0;
    loop {
        let before = generation::read_pointer(dir).ok().flatten();
        let r = choose_once(dir, intact_only);
        let moved = generation::read_pointer(dir).ok().flatten() != before;
        attempt += 1;
        let fell_back = match &r {
            Ok((_, note)) => note.is_some(),
            Err(_) => true,
        };
        if !(moved && fell_back && attempt < 4) {
            return r;
        }
    }
}

fn choose_once(dir: &Path, intact_only: bool) -> Result<(GenFile, Option<String>), StoreError> {
    let pointer = match generation::read_pointer(dir) {
        Ok(p) => p,
        Err(e @ StoreError::BadPointer { .. }) => {
            return choose_from(dir, None, vec![e.to_string()], intact_only);
        }
        Err(e) => return Err(e),
    };
    if let Some(p) = &pointer {
        p.check_schema(dir)?;
    }
    let problems = if pointer.is_none() && !generation::list_generations(dir)?.is_empty() {
        vec![format!(
            "{} is missing",
            dir.join(generation::CURRENT).display()
        )]
    } else {
        Vec::new()
    };
    choose_from(dir, pointer.map(|p| p.generation), problems, intact_only)
}

fn choose_from(
    dir: &Path,
    current: Option<u64>,
    mut problems: Vec<String>,
    intact_only: bool,
) -> Result<(GenFile, Option<String>), StoreError> {
    let gens = generation::list_generations(dir)?;
    if gens.is_empty() && current.is_none() {
        if generation::has_old_layout(dir) {
            return Err(StoreError::OldLayout {
                path: dir.to_path_buf(),
            });
        }
        if problems.is_empty() {
            return Err(StoreError::NoGeneration {
                path: dir.to_path_buf(),
            });
        }
    }
    // CURRENT's generation first, then older ones newest first, then unpublished newer ones.
    let mut order: Vec<u64> = current.into_iter().collect();
    order.extend(
        gens.iter()
            .rev()
            .filter(|&&g| current.is_none_or(|c| g < c)),
    );
    order.extend(
        gens.iter()
            .rev()
            .filter(|&&g| current.is_some_and(|c| g > c)),
    );
    let mut damaged: Option<GenFile> = None;
    for g in order {
        let path = gen_file::file_path(dir, g);
        if !path.exists() {
            problems.push(format!(
                "generation {g} (named by CURRENT) has no file {}",
                path.display()
            ));
            continue;
        }
        match GenFile::read(&path) {
            Ok(f) if f.intact() => {
                let note = (!problems.is_empty()).then(|| {
                    format!(
                        "{}; serving generation {g}, the newest intact one (`graspdb build` repairs the store, `graspdb verify` shows the damage)",
                        problems.join("; ")
                    )
                });
                return Ok((f, note));
            }
            Ok(f) if !intact_only => {
                let note = (!problems.is_empty()).then(|| problems.join("; "));
                return Ok((f, note));
            }
            Ok(f) => {
                problems.push(format!("generation {g} is damaged: {}", f.damage_summary()));
                if damaged.is_none() {
                    damaged = Some(f);
                }
            }
            Err(e @ StoreError::SchemaVersion { .. }) => return Err(e),
            Err(e) => problems.push(e.to_string()),
        }
    }
    match damaged {
        Some(f) => {
            let note = format!(
                "{}; no generation is intact: serving generation {} without its damaged records",
                problems.join("; "),
                f.generation()
            );
            Ok((f, Some(note)))
        }
        None => Err(StoreError::NoReadableGeneration {
            path: dir.to_path_buf(),
            reason: problems.join("; "),
        }),
    }
}

impl Store {
    /// Opens the generation readers serve (see the module doc): the one named by
    /// `dir/CURRENT`, or the newest intact one when that is missing or damaged (with a warning).
    ///
    /// Errors: [`StoreError::NotFound`] when `dir` does not exist, [`StoreError::NoGeneration`]
    /// when no build has completed there, [`StoreError::SchemaVersion`] for a store of another
    /// schema version, [`StoreError::NoReadableGeneration`] when no generation can be read.
    pub fn open(dir: &Path) -> Result<Store, StoreError> {
        let (file, note) = choose(dir)?;
        if let Some(n) = &note {
            tracing::warn!("{}: {n}", dir.display());
        }
        Ok(Store {
            dir: dir.to_path_buf(),
            file: Arc::new(file),
            note,
        })
    }

    /// The same as [`Store::open`] (every tree is in the generation file, the patch
    /// descriptors included).
    pub fn open_all(dir: &Path) -> Result<Store, StoreError> {
        Store::open(dir)
    }

    /// Opens one generation file, whatever `CURRENT` says (used by `verify` and tests).
    pub fn open_generation(dir: &Path, generation: u64) -> Result<Store, StoreError> {
        let file = GenFile::read(&gen_file::file_path(dir, generation))?;
        Ok(Store {
            dir: dir.to_path_buf(),
            file: Arc::new(file),
            note: None,
        })
    }

    /// Why this view is not simply the generation `CURRENT` names (a fallback), if it is not.
    pub fn fallback_note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// The generation `dir/CURRENT` names, reading only the pointer file (cheap enough to
    /// poll). `Ok(None)` when there is no pointer.
    pub fn current_generation_id(dir: &Path) -> Result<Option<u64>, StoreError> {
        Ok(generation::read_pointer(dir)?.map(|p| p.generation))
    }

    /// The store identity and generation `dir/CURRENT` names (only the pointer is read).
    pub fn current_identity(dir: &Path) -> Result<Option<(StoreId, u64)>, StoreError> {
        Ok(generation::read_pointer(dir)?.map(|p| (p.store_id, p.generation)))
    }

    /// The store's identity (a UUID made when its first generation was written).
    pub fn store_id(&self) -> StoreId {
        self.file.header.store_id
    }

    /// The generation file this view was read from.
    pub fn generation_path(&self) -> &Path {
        &self.file.path
    }

    /// The generation this view was loaded from.
    pub fn generation(&self) -> u64 {
        self.file.generation()
    }

    /// The store directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn decode_all<T: DeserializeOwned>(&self, name: &'static str) -> Result<Vec<T>, StoreError> {
        self.file
            .records(name)
            .map(|(k, v)| record::decode(name, k, v, &self.file.path))
            .collect()
    }

    fn decode_prefix<T: DeserializeOwned>(
        &self,
        name: &'static str,
        prefix: &[u8],
    ) -> Result<Vec<T>, StoreError> {
        let mut out = Vec::new();
        if let Some(t) = self.file.trees.get(name) {
            for (k, _) in t.range(prefix.to_vec()..) {
                if !k.starts_with(prefix) {
                    break;
                }
                let v = self.file.raw(name, k).unwrap_or_default();
                out.push(record::decode(name, k, v, &self.file.path)?);
            }
        }
        Ok(out)
    }

    fn decode_one<T: DeserializeOwned>(
        &self,
        name: &'static str,
        key: &[u8],
    ) -> Result<Option<T>, StoreError> {
        match self.file.raw(name, key) {
            None => Ok(None),
            Some(v) => record::decode(name, key, v, &self.file.path).map(Some),
        }
    }

    /// Every hand, by name; the first damaged hand record is an error (readers that should
    /// serve the other hands use [`Store::hands_checked`]).
    pub fn hands(&self) -> Result<Vec<HandModel>, StoreError> {
        self.decode_all(trees::HANDS)
    }

    /// One hand.
    pub fn hand(&self, name: &str) -> Result<Option<HandModel>, StoreError> {
        self.decode_one(trees::HANDS, &keys::name(name))
    }

    /// Every object record, by name; the first damaged object record is an error (readers that
    /// should serve the other objects use [`Store::objects_checked`]).
    pub fn objects(&self) -> Result<Vec<ObjectRecord>, StoreError> {
        self.decode_all(trees::OBJECTS)
    }

    /// One object record.
    pub fn object(&self, name: &str) -> Result<Option<ObjectRecord>, StoreError> {
        self.decode_one(trees::OBJECTS, &keys::name(name))
    }

    /// The grasp sets of one object and hand, one per preshape, in preshape-name order.
    pub fn grasp_sets(&self, object: &str, hand: &str) -> Result<Vec<GraspSet>, StoreError> {
        self.decode_prefix(trees::GRASPS, &keys::object_hand_prefix(object, hand))
    }

    /// Every grasp of one object and hand, all preshapes (preshape-name order, then placement
    /// rank). Empty when the object or hand is unknown.
    pub fn grasps(&self, object: &str, hand: &str) -> Result<Vec<Grasp>, StoreError> {
        Ok(self
            .grasp_sets(object, hand)?
            .into_iter()
            .flat_map(|s| s.grasps)
            .collect())
    }

    /// Every grasp set in the store, in (object, hand, preshape) order.
    pub fn all_grasp_sets(&self) -> Result<Vec<GraspSet>, StoreError> {
        self.decode_all(trees::GRASPS)
    }

    /// Every grasp set that decodes, and every one that does not, apart: a damaged record
    /// (checksum mismatch, bad framing) costs only its own (object, hand, preshape), so a
    /// server can keep serving the rest and refuse exactly the damaged pair.
    pub fn grasp_sets_checked(&self) -> (Vec<GraspSet>, Vec<DamagedGraspSet>) {
        let (mut good, mut damaged) = (Vec::new(), Vec::new());
        self.for_each_grasp_set_checked(|r| match r {
            Ok(set) => good.push(set),
            Err(d) => damaged.push(d),
        });
        (good, damaged)
    }

    /// [`Store::grasp_sets_checked`] one grasp set at a time, holding none of them (what a
    /// reader that only counts, such as `list`, needs on a large store).
    pub fn for_each_grasp_set_checked(&self, mut f: impl FnMut(Result<GraspSet, DamagedGraspSet>)) {
        self.decode_each_checked(trees::GRASPS, |r| {
            f(r.map_err(|(names, reason)| {
                let mut names = names.into_iter();
                DamagedGraspSet {
                    object: names.next(),
                    hand: names.next(),
                    preshape: names.next(),
                    reason,
                }
            }))
        });
    }

    /// Every hand that decodes, and every one that does not, apart (as
    /// [`Store::grasp_sets_checked`]): a damaged hand record costs only that hand, so readers
    /// can serve the other hands and refuse this one by name.
    pub fn hands_checked(&self) -> (Vec<HandModel>, Vec<DamagedHand>) {
        self.decode_named_checked(trees::HANDS)
    }

    /// Every object record that decodes, and every one that does not, apart (as
    /// [`Store::hands_checked`]): a damaged object record costs only that object.
    pub fn objects_checked(&self) -> (Vec<ObjectRecord>, Vec<DamagedObject>) {
        self.decode_named_checked(trees::OBJECTS)
    }

    /// Every record of a tree keyed by one name that decodes, and every one that does not,
    /// named from its key: the file's index holds the keys apart from the records' bytes, so a
    /// damaged record can still be named.
    fn decode_named_checked<T: DeserializeOwned>(
        &self,
        tree: &'static str,
    ) -> (Vec<T>, Vec<DamagedNamed>) {
        let (mut good, mut damaged) = (Vec::new(), Vec::new());
        self.decode_each_checked(tree, |r| match r {
            Ok(t) => good.push(t),
            Err((names, reason)) => damaged.push(DamagedNamed {
                name: names.into_iter().next(),
                reason,
            }),
        });
        (good, damaged)
    }

    /// Decodes every record of `tree` one at a time, holding none of them: `f` gets each
    /// decoded record, or the string parts of its key and the error.
    fn decode_each_checked<T: DeserializeOwned>(
        &self,
        tree: &'static str,
        mut f: impl FnMut(Result<T, (Vec<String>, String)>),
    ) {
        for (k, v) in self.file.records(tree) {
            f(
                record::decode::<T>(tree, k, v, &self.file.path).map_err(|error| {
                    let names = keys::decode(k)
                        .map(|parts| {
                            parts
                                .into_iter()
                                .filter_map(|p| match p {
                                    keys::OwnedKeyPart::Str(s) => Some(s),
                                    keys::OwnedKeyPart::U32(_) => None,
                                })
                                .collect()
                        })
                        .unwrap_or_default();
                    (names, error.to_string())
                }),
            );
        }
    }

    /// The ranked placements of one (object, hand, preshape), by dissimilarity.
    pub fn placements(
        &self,
        object: &str,
        hand: &str,
        preshape: &str,
    ) -> Result<Vec<HandPlacement>, StoreError> {
        let key = keys::object_hand_preshape(object, hand, preshape);
        Ok(self
            .decode_one::<PlacementList>(trees::PLACEMENTS, &key)?
            .map(|p| p.placements)
            .unwrap_or_default())
    }

    /// The welded mesh of an object (object frame), for export and rendering.
    pub fn object_mesh(&self, object: &str) -> Result<Option<StoredMesh>, StoreError> {
        self.decode_one(trees::OBJECT_MESHES, &keys::name(object))
    }

    /// The object's patch descriptors in sample order (only with [`Store::open_all`]).
    pub fn object_patches(&self, object: &str) -> Result<Vec<PatchDescriptor>, StoreError> {
        self.decode_prefix(trees::OBJECT_PATCHES, &keys::name(object))
    }

    /// Every hand patch record (only with [`Store::open_all`]).
    pub fn hand_patches(&self) -> Result<Vec<HandPatchRecord>, StoreError> {
        self.decode_all(trees::HAND_PATCHES)
    }

    /// The build metadata of this generation.
    pub fn metadata(&self) -> Result<BuildMetadata, StoreError> {
        let key = build_key(trees::KEY_METADATA);
        self.decode_one(trees::BUILD, &key)?
            .ok_or_else(|| StoreError::Corrupt {
                path: self.file.path.clone(),
                tree: trees::BUILD.to_string(),
                key: keys::display(&key),
                reason: "build metadata record is missing".to_string(),
            })
    }

    /// Verifies every record's checksum; returns the number of records, or the first damaged
    /// one as [`StoreError::Corrupt`].
    pub fn verify(&self) -> Result<usize, StoreError> {
        if let Some(d) = self.file.damaged.first() {
            return Err(StoreError::Corrupt {
                path: self.file.path.clone(),
                tree: d.tree.clone(),
                key: d.key.clone(),
                reason: d.reason.clone(),
            });
        }
        Ok(self.file.trees.values().map(|t| t.len()).sum())
    }

    /// The verified payloads of every tree except `build`, as stored: keys and payload bytes,
    /// by tree (what `merge` copies).
    pub fn verified_payloads(&self) -> Result<Content, StoreError> {
        let mut out = BTreeMap::new();
        for name in trees::ALL {
            if name == trees::BUILD {
                continue;
            }
            let mut m = BTreeMap::new();
            for (k, v) in self.file.records(name) {
                m.insert(
                    k.to_vec(),
                    record::verify(name, k, v, &self.file.path)?.to_vec(),
                );
            }
            out.insert(name.to_string(), m);
        }
        Ok(out)
    }

    /// What two stores must share to hold the same data (used to compare a resumed, merged or
    /// sharded build with a clean one): [`Store::verified_payloads`] with the stage timings of
    /// objects and grasp sets zeroed, since they measure how long a build took, not what it
    /// built.
    pub fn content(&self) -> Result<Content, StoreError> {
        let mut out = self.verified_payloads()?;
        for (name, tree) in out.iter_mut() {
            for (k, payload) in tree.iter_mut() {
                // Re-frame so the payload decodes through the one checked path.
                let framed = record::frame(name, k, SCHEMA_VERSION, payload);
                let path = &self.file.path;
                let zeroed = match name.as_str() {
                    trees::OBJECTS => {
                        let mut o: ObjectRecord = record::decode(name, k, &framed, path)?;
                        o.timings = Default::default();
                        record::encode(name, k, &o)?
                    }
                    trees::GRASPS => {
                        let mut g: GraspSet = record::decode(name, k, &framed, path)?;
                        g.timings = Default::default();
                        record::encode(name, k, &g)?
                    }
                    _ => continue,
                };
                *payload = record::verify(name, k, &zeroed, path)?.to_vec();
            }
        }
        Ok(out)
    }
}
