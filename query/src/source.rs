//! Where indexes come from, and the hot-reload thread.
//!
//! [`IndexSource`] is the small read interface the server needs from a store: a cheap
//! "which generation is current" and a full load. The reload thread polls the cheap call and,
//! when the generation changes, loads and builds the new index on its own thread and hands it
//! to the server loop over a channel (the server swaps the `Arc`; see `server`).

use crate::index::{GraspIndex, IndexInput};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// A failure to read the source; the message names the store and record at fault.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SourceError(pub String);

/// What a source is at: its store identity (a UUID; all zero when the source has none) and
/// generation. A store deleted and built again restarts at generation 1 with a new identity, so
/// comparing both (not the generation alone) is what makes a server reload it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SourceIdentity {
    pub store: [u8; 16],
    pub generation: u64,
}

/// A readable grasp source (a store directory, or anything else).
pub trait IndexSource: Send + 'static {
    /// The current generation id, cheaply (no records read); `None` when there is none yet.
    fn current_generation(&self) -> Result<Option<u64>, SourceError>;
    /// The current identity, cheaply; by default the generation with no store identity.
    fn current_identity(&self) -> Result<Option<SourceIdentity>, SourceError> {
        Ok(self.current_generation()?.map(|generation| SourceIdentity {
            store: [0; 16],
            generation,
        }))
    }
    /// Everything the index needs, from the current generation.
    fn load(&self) -> Result<IndexInput, SourceError>;
}

/// Loads and builds an index from a source.
pub fn build_index(source: &dyn IndexSource) -> Result<GraspIndex, SourceError> {
    let input = source.load()?;
    GraspIndex::build(input).map_err(|e| SourceError(e.to_string()))
}

/// Lowers the calling thread's scheduling priority to nice 19, so that loading and building a
/// new index (seconds of CPU for a large store) yields the cores to the server loop and its
/// clients on a busy machine: requests during a reload then wait less. Linux keeps a nice value
/// per thread, so only the calling thread is affected. Best effort: returns whether it worked.
pub fn lower_thread_priority() -> bool {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: plain syscalls with no pointers; gettid cannot fail, and setpriority only
        // reads its integer arguments.
        unsafe {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            libc::setpriority(libc::PRIO_PROCESS, tid, 19) == 0
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

/// Spawns the reload thread (at the lowest priority, see [`lower_thread_priority`]): every `interval` it compares the source's generation with the
/// last one sent (`initial`), and on a change builds the new index and sends it. A failed load
/// is logged and retried on the next change or tick; the server keeps serving the old index.
/// The thread ends when `stop` is set or the server side of the channel is gone.
pub fn spawn_reloader<S: IndexSource>(
    source: S,
    initial: Option<SourceIdentity>,
    interval: Duration,
    updates: Sender<Arc<GraspIndex>>,
    stop: Arc<AtomicBool>,
) -> std::io::Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name("graspdb-reload".into())
        .spawn(move || {
            lower_thread_priority();
            let mut served = initial;
            let mut failed: Option<SourceIdentity> = None;
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(interval);
                let current = match source.current_identity() {
                    Ok(g) => g,
                    Err(e) => {
                        tracing::warn!("reading the current generation: {e}");
                        continue;
                    }
                };
                if current.is_none() || current == served || current == failed {
                    continue;
                }
                match build_index(&source) {
                    Ok(ix) => {
                        if updates.send(Arc::new(ix)).is_err() {
                            return;
                        }
                        // What was current when the load began (a newer one reloads next tick).
                        served = current;
                        failed = None;
                    }
                    Err(e) => {
                        tracing::warn!("loading generation {current:?}: {e}");
                        failed = current;
                    }
                }
            }
        })
}

/// A store directory (`graspdb_store::Store`) as an index source.
#[derive(Debug, Clone)]
pub struct StoreSource {
    pub dir: std::path::PathBuf,
}

impl StoreSource {
    pub fn new(dir: &std::path::Path) -> StoreSource {
        StoreSource {
            dir: dir.to_path_buf(),
        }
    }
}

/// Reads an opened store into an index input: every hand, every object, and the grasps of each
/// (object, hand) over all preshapes. A grasp record that fails its checksum does not fail the
/// load: its (object, hand) pair goes into `damaged` (logged as a warning), so the index refuses
/// exactly that pair and serves the rest until the next build repairs it. A damaged hand or
/// object record likewise goes into `damaged_hands` or `damaged_objects`: that hand or object
/// is refused, the others are served.
pub fn input_from_store(
    store: &graspdb_store::Store,
) -> Result<IndexInput, graspdb_store::StoreError> {
    let (hands, bad_hands) = store.hands_checked();
    let damaged_hands = damaged_named(bad_hands, "hand");
    let (objects, bad_objects) = store.objects_checked();
    let damaged_objects = damaged_named(bad_objects, "object");
    let objects = objects
        .into_iter()
        .map(|o| crate::index::ObjectInfo {
            name: o.name,
            object_scale: o.object_scale,
        })
        .collect();
    let mut sets: std::collections::BTreeMap<(String, String), Vec<graspdb_schema::Grasp>> =
        std::collections::BTreeMap::new();
    let (good, bad) = store.grasp_sets_checked();
    for set in good {
        sets.entry((set.object, set.hand))
            .or_default()
            .extend(set.grasps);
    }
    let damaged = bad
        .into_iter()
        .map(|d| {
            tracing::warn!("not serving a damaged grasp record: {}", d.reason);
            crate::index::DamagedPair::from(d)
        })
        .collect();
    Ok(IndexInput {
        generation: store.generation(),
        store_id: store.store_id().0,
        hands,
        objects,
        sets: sets
            .into_iter()
            .map(|((object, hand), grasps)| crate::index::GraspSet {
                object,
                hand,
                grasps,
            })
            .collect(),
        damaged,
        damaged_hands,
        damaged_objects,
    })
}

/// The index's names for damaged hand or object records (`what`), each logged as a warning.
fn damaged_named(
    bad: Vec<graspdb_store::reader::DamagedNamed>,
    what: &str,
) -> Vec<crate::index::RefusedRecord> {
    bad.into_iter()
        .map(|d| {
            tracing::warn!("not serving a damaged {what} record: {}", d.reason);
            d.into()
        })
        .collect()
}

impl IndexSource for StoreSource {
    fn current_generation(&self) -> Result<Option<u64>, SourceError> {
        graspdb_store::Store::current_generation_id(&self.dir)
            .map_err(|e| SourceError(e.to_string()))
    }

    fn current_identity(&self) -> Result<Option<SourceIdentity>, SourceError> {
        Ok(graspdb_store::Store::current_identity(&self.dir)
            .map_err(|e| SourceError(e.to_string()))?
            .map(|(id, generation)| SourceIdentity {
                store: id.0,
                generation,
            }))
    }

    fn load(&self) -> Result<IndexInput, SourceError> {
        let store =
            graspdb_store::Store::open(&self.dir).map_err(|e| SourceError(e.to_string()))?;
        input_from_store(&store).map_err(|e| SourceError(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::index::tests::{grasp, test_hand};
    use crate::index::{GraspIndex, LookupError, Query};
    use graspdb_schema::StoredMesh;

    /// A one-generation store of objects "cup" and "mug", hands "duo" and "sah" with one grasp
    /// per (object, hand), and one byte of the record `key` of `tree` flipped. Returns the store
    /// and its generation file.
    fn store_with_a_flipped_record(
        dir: &std::path::Path,
        tree: &str,
        key: &[u8],
    ) -> (graspdb_store::Store, std::path::PathBuf) {
        let w = graspdb_store::StoreWriter::begin(dir).unwrap();
        let mesh = StoredMesh {
            positions: vec![],
            triangles: vec![],
            normals: vec![],
        };
        for o in ["cup", "mug"] {
            w.put_object(&graspdb_test_records::object_record(o), &mesh, &[])
                .unwrap();
        }
        for h in ["duo", "sah"] {
            w.put_hand(&test_hand(h)).unwrap();
            for o in ["cup", "mug"] {
                let g = vec![grasp("wide", 0.2, 0.5, 0.0)];
                w.put_results(&graspdb_test_records::grasp_set(o, h, "wide", g), &[])
                    .unwrap();
            }
        }
        let g = w.commit(&graspdb_test_records::metadata(&[])).unwrap();
        let path = graspdb_store::gen_file::file_path(dir, g);
        let file = graspdb_store::gen_file::GenFile::read(&path).unwrap();
        let span = file.record_span(tree, key).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[span.start + span.len() / 2] ^= 0x04;
        std::fs::write(&path, bytes).unwrap();
        (graspdb_store::Store::open(dir).unwrap(), path)
    }

    fn on<'q>(object: &'q str, hand: &'q str) -> Query<'q> {
        Query {
            hand: Some(hand),
            ..Query::new(object)
        }
    }

    /// Asserts that `damaged` is the one record `name`, its reason naming `tree` and `file`.
    fn only_damaged(
        damaged: &[crate::index::RefusedRecord],
        name: &str,
        tree: &str,
        file: &std::path::Path,
    ) {
        assert_eq!(damaged.len(), 1, "{damaged:?}");
        assert_eq!(damaged[0].name, name);
        let reason = &damaged[0].reason;
        assert!(reason.contains(&file.display().to_string()), "{reason}");
        assert!(reason.contains(&format!("`{tree}`")), "{reason}");
    }

    /// The index input of a [`store_with_a_flipped_record`] whose record `name` of `tree`
    /// (`hands` or `objects`) is damaged, checked to name that one record.
    fn input_with_a_damaged(tree: &str, name: &str) -> IndexInput {
        let dir = tempfile::tempdir().unwrap();
        let key = graspdb_store::keys::name(name);
        let (store, path) = store_with_a_flipped_record(dir.path(), tree, &key);
        let input = input_from_store(&store).unwrap();
        let damaged = match tree {
            "hands" => &input.damaged_hands,
            _ => &input.damaged_objects,
        };
        only_damaged(damaged, name, tree, &path);
        input
    }

    /// Regression: one damaged hand record used to fail the service's whole index load, so no
    /// hand of the store was served.
    #[test]
    fn a_damaged_hand_record_does_not_fail_the_index_load() {
        let input = input_with_a_damaged("hands", "duo");
        assert_eq!(input.hands.len(), 1);
        let idx = GraspIndex::build(input).unwrap();
        assert_eq!(idx.select(&on("mug", "sah")).unwrap().iter().count(), 1);
        assert_eq!(
            idx.select(&on("mug", "duo")).err(),
            Some(LookupError::DamagedHand)
        );
    }

    /// Regression: one damaged object record failed the service's whole index load
    /// (`Store::objects`), so no object of the store was served.
    #[test]
    fn a_damaged_object_record_does_not_fail_the_index_load() {
        let input = input_with_a_damaged("objects", "cup");
        assert_eq!(input.objects.len(), 1);
        let idx = GraspIndex::build(input).unwrap();
        for hand in ["duo", "sah"] {
            assert_eq!(idx.select(&on("mug", hand)).unwrap().iter().count(), 1);
            assert_eq!(
                idx.select(&on("cup", hand)).err(),
                Some(LookupError::DamagedObject)
            );
        }
        assert_eq!(idx.len(), 2, "the damaged object's grasps are not indexed");
    }
}
