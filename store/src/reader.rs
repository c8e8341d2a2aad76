//! [`Store`]: a read-only snapshot of the current generation.
//!
//! sled locks a database exclusively, so a reader that kept it open would lock out every other
//! reader (the query server and `graspdb list` at once). [`Store::open`] therefore opens the
//! generation named by `CURRENT`, checks its schema version and completion marker, copies the
//! raw records of the trees it serves into memory, and closes it again. Records stay encoded
//! in memory and each is checksum-verified when decoded, so a damaged record is reported as
//! [`StoreError::Corrupt`] and never served.

use crate::generation::{self, generation_dir};
use crate::record;
use crate::trees::{self, build_key};
use crate::StoreError;
use graspdb_schema::store_records::{GraspSet, HandPatchRecord, PlacementList};
use graspdb_schema::{
    keys, BuildMetadata, Grasp, HandModel, HandPlacement, ObjectRecord, PatchDescriptor,
    StoredMesh, SCHEMA_VERSION,
};
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Raw records of one tree: key bytes → framed record bytes.
pub type RawTree = BTreeMap<Vec<u8>, Vec<u8>>;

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

/// A read-only, in-memory view of a store's current generation.
#[derive(Debug, Clone)]
pub struct Store {
    dir: PathBuf,
    generation_path: PathBuf,
    generation: u64,
    trees: BTreeMap<&'static str, RawTree>,
}

/// Which trees a [`Store`] loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Load {
    /// Everything the read API serves (not the patch descriptors).
    Serving,
    /// Every tree.
    All,
}

impl Store {
    /// Opens the generation named by `dir/CURRENT`.
    ///
    /// Errors: [`StoreError::NotFound`] when `dir` does not exist, [`StoreError::NoGeneration`]
    /// when no build has completed there, [`StoreError::SchemaVersion`] for a store of another
    /// schema version, [`StoreError::Incomplete`] when the generation lacks its marker.
    pub fn open(dir: &Path) -> Result<Store, StoreError> {
        Store::open_with(dir, Load::Serving)
    }

    /// Like [`Store::open`], and also loads the hand and object patch descriptors.
    pub fn open_all(dir: &Path) -> Result<Store, StoreError> {
        Store::open_with(dir, Load::All)
    }

    fn open_with(dir: &Path, load: Load) -> Result<Store, StoreError> {
        // A writer may prune the generation we just read the pointer for (it keeps the newest
        // few, so this needs two commits within our open): read the pointer again and retry.
        let mut last = None;
        for _ in 0..3 {
            let Some(ptr) = generation::read_pointer(dir)? else {
                return Err(StoreError::NoGeneration {
                    path: dir.to_path_buf(),
                });
            };
            if ptr.schema != SCHEMA_VERSION {
                return Err(StoreError::SchemaVersion {
                    path: dir.to_path_buf(),
                    found: ptr.schema,
                    expected: SCHEMA_VERSION,
                });
            }
            match Store::load(dir, ptr.generation, load) {
                Err(StoreError::BadPointer { path, reason }) => {
                    last = Some(StoreError::BadPointer { path, reason });
                }
                other => return other,
            }
        }
        Err(last.unwrap_or_else(|| StoreError::NoGeneration {
            path: dir.to_path_buf(),
        }))
    }

    fn load(dir: &Path, generation: u64, load: Load) -> Result<Store, StoreError> {
        let gpath = generation_dir(dir, generation);
        let db = crate::db::open(&gpath, false)?;
        let build = db
            .open_tree(trees::BUILD)
            .map_err(|e| StoreError::sled(&gpath, e))?;
        check_schema(&build, &gpath)?;
        let complete = build
            .get(build_key(trees::KEY_COMPLETE))
            .map_err(|e| StoreError::sled(&gpath, e))?;
        match complete {
            None => return Err(StoreError::Incomplete { path: gpath }),
            Some(bytes) => {
                let key = build_key(trees::KEY_COMPLETE);
                let marked: u64 = record::decode(trees::BUILD, &key, &bytes, &gpath)?;
                if marked != generation {
                    return Err(StoreError::Corrupt {
                        tree: trees::BUILD.to_string(),
                        key: keys::display(&key),
                        reason: format!(
                            "completion marker says generation {marked}, directory is {generation}"
                        ),
                    });
                }
            }
        }
        let mut map = BTreeMap::new();
        for name in trees::ALL {
            if load == Load::Serving
                && (name == trees::OBJECT_PATCHES || name == trees::HAND_PATCHES)
            {
                continue;
            }
            let tree = db
                .open_tree(name)
                .map_err(|e| StoreError::sled(&gpath, e))?;
            let mut raw = RawTree::new();
            for kv in tree.iter() {
                let (k, v) = kv.map_err(|e| StoreError::sled(&gpath, e))?;
                raw.insert(k.to_vec(), v.to_vec());
            }
            map.insert(name, raw);
        }
        drop(db);
        Ok(Store {
            dir: dir.to_path_buf(),
            generation_path: gpath,
            generation,
            trees: map,
        })
    }

    /// The generation `dir/CURRENT` names, reading only the pointer file (cheap enough to
    /// poll). `Ok(None)` when no generation was completed yet.
    pub fn current_generation_id(dir: &Path) -> Result<Option<u64>, StoreError> {
        Ok(generation::read_pointer(dir)?.map(|p| p.generation))
    }

    /// The generation this view was loaded from.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// The store directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn tree(&self, name: &str) -> Option<&RawTree> {
        self.trees.get(name)
    }

    fn decode_all<T: DeserializeOwned>(&self, name: &'static str) -> Result<Vec<T>, StoreError> {
        let mut out = Vec::new();
        if let Some(t) = self.tree(name) {
            for (k, v) in t {
                out.push(record::decode(name, k, v, &self.generation_path)?);
            }
        }
        Ok(out)
    }

    fn decode_prefix<T: DeserializeOwned>(
        &self,
        name: &'static str,
        prefix: &[u8],
    ) -> Result<Vec<T>, StoreError> {
        let mut out = Vec::new();
        if let Some(t) = self.tree(name) {
            for (k, v) in t.range(prefix.to_vec()..) {
                if !k.starts_with(prefix) {
                    break;
                }
                out.push(record::decode(name, k, v, &self.generation_path)?);
            }
        }
        Ok(out)
    }

    fn decode_one<T: DeserializeOwned>(
        &self,
        name: &'static str,
        key: &[u8],
    ) -> Result<Option<T>, StoreError> {
        match self.tree(name).and_then(|t| t.get(key)) {
            None => Ok(None),
            Some(v) => record::decode(name, key, v, &self.generation_path).map(Some),
        }
    }

    /// Every hand, by name.
    pub fn hands(&self) -> Result<Vec<HandModel>, StoreError> {
        self.decode_all(trees::HANDS)
    }

    /// One hand.
    pub fn hand(&self, name: &str) -> Result<Option<HandModel>, StoreError> {
        self.decode_one(trees::HANDS, &keys::name(name))
    }

    /// Every object record, by name.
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
    /// server can keep serving the rest and refuse exactly the damaged pair. The names of a
    /// damaged record come from its key, which is stored outside the damaged bytes.
    pub fn grasp_sets_checked(&self) -> (Vec<GraspSet>, Vec<DamagedGraspSet>) {
        let (mut good, mut damaged) = (Vec::new(), Vec::new());
        let Some(t) = self.tree(trees::GRASPS) else {
            return (good, damaged);
        };
        for (k, v) in t {
            match record::decode::<GraspSet>(trees::GRASPS, k, v, &self.generation_path) {
                Ok(set) => good.push(set),
                Err(error) => {
                    let names: Vec<String> = match keys::decode(k) {
                        Ok(parts) => parts
                            .into_iter()
                            .filter_map(|p| match p {
                                keys::OwnedKeyPart::Str(s) => Some(s),
                                keys::OwnedKeyPart::U32(_) => None,
                            })
                            .collect(),
                        Err(_) => Vec::new(),
                    };
                    let mut names = names.into_iter();
                    damaged.push(DamagedGraspSet {
                        object: names.next(),
                        hand: names.next(),
                        preshape: names.next(),
                        reason: error.to_string(),
                    });
                }
            }
        }
        (good, damaged)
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
                tree: trees::BUILD.to_string(),
                key: keys::display(&key),
                reason: "build metadata record is missing".to_string(),
            })
    }

    /// Verifies every loaded record's checksum; returns the first damaged one.
    pub fn verify(&self) -> Result<usize, StoreError> {
        let mut n = 0;
        for (name, t) in &self.trees {
            for (k, v) in t {
                if *name == trees::BUILD && k.as_slice() == build_key(trees::KEY_SCHEMA).as_ref() {
                    continue;
                }
                record::verify(name, k, v, &self.generation_path)?;
                n += 1;
            }
        }
        Ok(n)
    }

    /// The verified payloads of every loaded tree except `build`: what two stores must share
    /// to hold the same data (used to compare a resumed, merged or sharded build with a clean
    /// one). Keys and payload bytes, by tree.
    pub fn content(&self) -> Result<Content, StoreError> {
        let mut out = BTreeMap::new();
        for (name, t) in &self.trees {
            if *name == trees::BUILD {
                continue;
            }
            let mut m = BTreeMap::new();
            for (k, v) in t {
                m.insert(
                    k.clone(),
                    record::verify(name, k, v, &self.generation_path)?.to_vec(),
                );
            }
            out.insert(name.to_string(), m);
        }
        Ok(out)
    }
}

/// Checks the raw schema record of a generation's `build` tree.
pub(crate) fn check_schema(build: &sled::Tree, gpath: &Path) -> Result<(), StoreError> {
    let raw = build
        .get(build_key(trees::KEY_SCHEMA))
        .map_err(|e| StoreError::sled(gpath, e))?;
    let found = match raw.as_deref() {
        Some(&[a, b, c, d]) => u32::from_le_bytes([a, b, c, d]),
        Some(_) => {
            return Err(StoreError::Corrupt {
                tree: trees::BUILD.to_string(),
                key: keys::display(&build_key(trees::KEY_SCHEMA)),
                reason: "schema version record is not 4 bytes".to_string(),
            })
        }
        None => {
            return Err(StoreError::Incomplete {
                path: gpath.to_path_buf(),
            })
        }
    };
    if found != SCHEMA_VERSION {
        return Err(StoreError::SchemaVersion {
            path: gpath.to_path_buf(),
            found,
            expected: SCHEMA_VERSION,
        });
    }
    Ok(())
}
