//! Store lookups shared by the commands that read a store (`query`, `export`, `render`): one
//! object at a time (never a whole generation), the default-hand rule, the damage rule, and
//! errors that list the names that would have worked.
//!
//! Ranking is the query index's ([`graspdb_query::index`], whose order is
//! [`graspdb_schema::grasp::quality_order`]): [`rank`] builds an index of the one object and
//! selects from it, so the store path and the server rank alike by construction.

use crate::input;
use crate::json::{GraspJson, GraspsJson};
use graspdb_query::index::{
    DamagedPair, GraspIndex, IndexInput, LookupError, ObjectInfo, Query, RefusedRecord,
};
use graspdb_schema::ipc;
use graspdb_schema::{Grasp, HandModel, ObjectRecord, Pose};
use graspdb_store::reader::{self, DefaultHand};
use graspdb_store::{Store, StoreError, StoreId};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// Why a lookup failed. Refusals of a name list the valid ones.
#[derive(Debug, thiserror::Error)]
pub enum LookupFailure {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("no object {object:?} in {store} ({hint})")]
    UnknownObject {
        object: String,
        store: String,
        hint: String,
    },
    #[error("hand {spec:?} is not in the store (hands: {known})")]
    UnknownHand { spec: String, known: String },
    #[error("the store holds no hand")]
    NoHand,
    #[error(transparent)]
    UnknownPreshape(#[from] input::UnknownPreshape),
    #[error(
        "the stored grasps of ({object}, {hand}) are damaged and not served: {reason}; the next \
         `graspdb build` rebuilds them"
    )]
    Damaged {
        object: String,
        hand: String,
        reason: String,
    },
    #[error(
        "hand {hand:?} in {store} is damaged and not served: {reason}; `graspdb verify --store \
         {store}` shows the damage, a `graspdb build` with that hand rebuilds it"
    )]
    DamagedHand {
        hand: String,
        store: String,
        reason: String,
    },
    #[error(
        "the default hand {hand:?} (the first by name) in {store} is damaged and not served: \
         {reason}; {choose}, `graspdb verify --store {store}` shows the damage"
    )]
    DamagedDefaultHand {
        hand: String,
        store: String,
        reason: String,
        /// "pass `--hand <one of: a, b>` for an intact hand", or that no hand is intact.
        choose: String,
    },
    #[error(
        "object {object:?} in {store} is damaged and not served: {reason}; `graspdb verify \
         --store {store}` shows the damage, a `graspdb build` with that object rebuilds it"
    )]
    DamagedObject {
        object: String,
        store: String,
        reason: String,
    },
    #[error("indexing the grasps of {object:?}: {reason}")]
    Index { object: String, reason: String },
}

/// Opens a store for reading.
pub fn open_store(dir: &Path) -> Result<Store, LookupFailure> {
    Ok(Store::open(dir)?)
}

/// The object `name`, or an error naming the closest stored names (all of them when none is
/// close). A damaged object record is refused by name; other damaged ones cost nothing here.
pub fn object(store: &Store, name: &str) -> Result<ObjectRecord, LookupFailure> {
    match store.object(name) {
        Ok(Some(o)) => return Ok(o),
        Ok(None) => {}
        Err(e) => {
            return Err(LookupFailure::DamagedObject {
                object: name.to_string(),
                store: store.dir().display().to_string(),
                reason: e.to_string(),
            })
        }
    }
    // Damaged records are still names the user may have meant.
    let (intact, damaged) = store.objects_checked();
    let mut names: Vec<String> = intact.into_iter().map(|o| o.name).collect();
    names.extend(damaged.into_iter().filter_map(|d| d.name));
    names.sort();
    Err(LookupFailure::UnknownObject {
        object: name.to_string(),
        store: store.dir().display().to_string(),
        hint: close_names(name, &names),
    })
}

/// "did you mean: a, b" for names within a small edit distance (or sharing a prefix or
/// substring), else "objects: every name" (the first 20).
pub fn close_names(name: &str, names: &[String]) -> String {
    let want = name.to_lowercase();
    let mut close: Vec<(usize, &String)> = names
        .iter()
        .filter_map(|n| {
            let l = n.to_lowercase();
            let d = edit_distance(&want, &l);
            let near = d <= 2.max(want.chars().count() / 3)
                || (want.len() >= 3 && (l.contains(&want) || want.contains(&l)));
            near.then_some((d, n))
        })
        .collect();
    close.sort();
    if !close.is_empty() {
        let c: Vec<&str> = close.iter().take(5).map(|(_, n)| n.as_str()).collect();
        return format!("did you mean: {}", c.join(", "));
    }
    if names.is_empty() {
        return "the store holds no objects".to_string();
    }
    let shown: Vec<&str> = names.iter().take(20).map(String::as_str).collect();
    let more = names.len().saturating_sub(shown.len());
    format!(
        "objects: {}{}",
        shown.join(", "),
        if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        }
    )
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(cur).min(row[j])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// The stored hands: those that decode, sorted by name (the index's order), and the damaged
/// ones (refused by name, see [`stored_hand`]).
#[derive(Debug, Clone)]
pub struct StoredHands {
    pub intact: Vec<HandModel>,
    /// Sorted by name.
    pub damaged: Vec<RefusedRecord>,
    store: String,
}

impl StoredHands {
    /// The refusal of a damaged hand `name`, if it is one.
    fn damaged(&self, name: &str) -> Option<LookupFailure> {
        self.damaged
            .iter()
            .find(|d| d.name == name)
            .map(|d| LookupFailure::DamagedHand {
                hand: d.name.clone(),
                store: self.store.clone(),
                reason: d.reason.clone(),
            })
    }
}

/// The stored hands; a damaged hand record costs only that hand.
pub fn hands(store: &Store) -> StoredHands {
    let (mut intact, bad) = store.hands_checked();
    intact.sort_by(|a, b| a.name.cmp(&b.name));
    let mut damaged: Vec<RefusedRecord> = bad.into_iter().map(RefusedRecord::from).collect();
    damaged.sort();
    StoredHands {
        intact,
        damaged,
        store: store.dir().display().to_string(),
    }
}

/// The stored hand a `--hand` spec names: a stored hand's name, or a hand file (or built-in
/// hand) whose model has a stored hand's name. The error lists the stored hands; a damaged
/// hand is refused by name.
pub fn stored_hand<'h>(hands: &'h StoredHands, spec: &str) -> Result<&'h HandModel, LookupFailure> {
    let by_name = |name: &str| -> Option<Result<&'h HandModel, LookupFailure>> {
        if let Some(h) = hands.intact.iter().find(|h| h.name == name) {
            return Some(Ok(h));
        }
        hands.damaged(name).map(Err)
    };
    if let Some(r) = by_name(spec) {
        return r;
    }
    let by_model = input::load_hand(spec)
        .ok()
        .and_then(|l| by_name(&l.model.name));
    by_model.unwrap_or_else(|| {
        Err(LookupFailure::UnknownHand {
            spec: spec.to_string(),
            known: hands
                .intact
                .iter()
                .map(|h| h.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
    })
}

/// The default hand: the first stored hand by name ([`reader::default_hand`], the rule the
/// service follows too). When that one is damaged it is refused, not replaced by the next. The
/// refusal says it is the default hand and lists the intact hands to pass as `--hand`.
pub fn default_hand(hands: &StoredHands) -> Result<&HandModel, LookupFailure> {
    let first_intact = hands.intact.first();
    let first_damaged = hands.damaged.first();
    match (
        reader::default_hand(
            first_intact.map(|h| h.name.as_str()),
            first_damaged.map(|d| d.name.as_str()),
        ),
        first_intact,
        first_damaged,
    ) {
        (DefaultHand::Intact, Some(h), _) => Ok(h),
        (DefaultHand::Damaged, _, Some(d)) => Err(LookupFailure::DamagedDefaultHand {
            hand: d.name.clone(),
            store: hands.store.clone(),
            reason: d.reason.clone(),
            choose: if hands.intact.is_empty() {
                "no stored hand is intact".to_string()
            } else {
                let names: Vec<&str> = hands.intact.iter().map(|h| h.name.as_str()).collect();
                format!(
                    "pass `--hand <one of: {}>` for an intact hand",
                    names.join(", ")
                )
            },
        }),
        _ => Err(LookupFailure::NoHand),
    }
}

/// Everything stored about one object for one hand.
#[derive(Debug, Clone)]
pub struct ObjectGrasps {
    pub generation: u64,
    /// The identity of the store read (made when the store was created).
    pub store_id: StoreId,
    pub object: ObjectRecord,
    pub hand: HandModel,
    /// Every grasp of (object, hand), all preshapes, in store order (preshape-name order, then
    /// as built): a grasp's position here is its `grasp_id` in the index and the service.
    pub grasps: Vec<Grasp>,
    /// Why there are no (stable) grasps, per preshape, as the build recorded it.
    pub reasons: Vec<String>,
    /// Other (object, hand) pairs whose stored grasps are damaged (not served).
    pub damaged_elsewhere: Vec<DamagedPair>,
    /// Other objects whose stored record is damaged (not served).
    pub damaged_objects: Vec<RefusedRecord>,
}

/// One object's grasps for one hand: `hand` is a spec ([`stored_hand`]); `None` is the default
/// hand, the first stored hand by name (as the index and the server do). A damaged record of
/// the chosen pair is an error; damaged records of other pairs are reported, not fatal.
pub fn object_grasps(
    store: &Store,
    object_name: &str,
    hand: Option<&str>,
) -> Result<ObjectGrasps, LookupFailure> {
    let object = object(store, object_name)?;
    let hands = hands(store);
    let hand = match hand {
        Some(spec) => stored_hand(&hands, spec)?,
        None => default_hand(&hands)?,
    }
    .clone();
    let sets = match store.grasp_sets(object_name, &hand.name) {
        Ok(sets) => sets,
        Err(e) => {
            return Err(LookupFailure::Damaged {
                object: object_name.to_string(),
                hand: hand.name.clone(),
                reason: e.to_string(),
            })
        }
    };
    let reasons = sets
        .iter()
        .flat_map(|s| {
            s.reasons
                .iter()
                .map(move |r| format!("{}: {r}", s.preshape))
        })
        .collect();
    let (mut damaged_elsewhere, damaged_objects) =
        damaged_elsewhere(store, object_name, &hand.name);
    // A damaged hand costs this object's grasps for that hand too.
    damaged_elsewhere.extend(hands.damaged.into_iter().map(|d| DamagedPair {
        object: object_name.to_string(),
        hand: d.name,
        reason: d.reason,
    }));
    Ok(ObjectGrasps {
        generation: store.generation(),
        store_id: store.store_id(),
        object,
        hand,
        grasps: sets.into_iter().flat_map(|s| s.grasps).collect(),
        reasons,
        damaged_elsewhere,
        damaged_objects,
    })
}

/// Damaged grasp records of other (object, hand) pairs and damaged records of other objects,
/// so that a reader can warn about them. Checksums only (cheap) unless one fails; then the
/// grasp and object records are decoded to name them.
fn damaged_elsewhere(
    store: &Store,
    object: &str,
    hand: &str,
) -> (Vec<DamagedPair>, Vec<RefusedRecord>) {
    if store.verify().is_ok() {
        return (Vec::new(), Vec::new());
    }
    // `object` itself is intact: a damaged one was refused before this.
    let objects = store
        .objects_checked()
        .1
        .into_iter()
        .map(RefusedRecord::from)
        .collect();
    // One grasp set at a time: only the damaged ones are kept.
    let mut pairs: Vec<DamagedPair> = Vec::new();
    store.for_each_grasp_set_checked(|r| {
        if let Err(d) = r {
            let d = DamagedPair::from(d);
            if !(d.object == object && d.hand == hand) {
                pairs.push(d);
            }
        }
    });
    pairs.dedup_by(|a, b| a.object == b.object && a.hand == b.hand);
    (pairs, objects)
}

/// Which grasps to rank, in the index's terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Filter {
    pub preshape: Option<String>,
    pub stable_only: bool,
    /// Keep grasps with ε ≥ this.
    pub min_epsilon: Option<f64>,
    /// World ← object.
    pub object_pose: Isometry3<f64>,
    /// Unit axis in the world and the cone half-angle (rad).
    pub approach: Option<(Vector3<f64>, f64)>,
}

impl Default for Filter {
    fn default() -> Filter {
        Filter {
            preshape: None,
            stable_only: false,
            min_epsilon: None,
            object_pose: Isometry3::identity(),
            approach: None,
        }
    }
}

/// One grasp of a ranking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranked {
    /// Position in [`ObjectGrasps::grasps`].
    pub source: usize,
    /// The wire id (`graspdb_schema::ipc::grasp_id`).
    pub grasp_id: u64,
    /// Unit approach direction in the world (the filter's object pose applied).
    pub approach: [f64; 3],
}

/// The grasps of `og` that pass `filter`, in rank order (the index's).
pub fn rank(og: &ObjectGrasps, filter: &Filter) -> Result<Vec<Ranked>, LookupFailure> {
    if let Some(p) = &filter.preshape {
        input::check_preshape(&og.hand, p)?;
    }
    let name = og.object.name.clone();
    let input = IndexInput {
        generation: og.generation,
        store_id: og.store_id.0,
        hands: vec![og.hand.clone()],
        objects: vec![ObjectInfo {
            name: name.clone(),
            object_scale: og.object.object_scale,
        }],
        sets: if og.grasps.is_empty() {
            Vec::new()
        } else {
            vec![graspdb_query::index::GraspSet {
                object: name.clone(),
                hand: og.hand.name.clone(),
                grasps: og.grasps.clone(),
            }]
        },
        damaged: Vec::new(),
        damaged_hands: Vec::new(),
        damaged_objects: Vec::new(),
    };
    let index = GraspIndex::build(input).map_err(|e| LookupFailure::Index {
        object: name.clone(),
        reason: e.to_string(),
    })?;
    let q = Query {
        object: &name,
        hand: Some(&og.hand.name),
        preshape: filter.preshape.as_deref(),
        stable_only: filter.stable_only,
        min_epsilon: filter.min_epsilon.unwrap_or(f64::NEG_INFINITY),
        object_pose: filter.object_pose,
        approach: filter.approach,
    };
    match index.select(&q) {
        Ok(sel) => Ok(sel
            .iter()
            .map(|e| {
                let a = sel.world_approach(e);
                Ranked {
                    source: e.source as usize,
                    grasp_id: e.grasp_id,
                    approach: [a.x, a.y, a.z],
                }
            })
            .collect()),
        // No grasps at all for this (object, hand): nothing to rank.
        Err(LookupError::UnknownHand) => Ok(Vec::new()),
        Err(e) => Err(LookupFailure::Index {
            object: name,
            reason: e.to_string(),
        }),
    }
}

fn to_iso(p: &Pose) -> Isometry3<f64> {
    let [x, y, z, w] = p.rotation;
    Isometry3::from_parts(
        Translation3::new(p.translation[0], p.translation[1], p.translation[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

fn from_iso(p: &Isometry3<f64>) -> Pose {
    let t = p.translation.vector;
    let q = p.rotation.coords; // [x, y, z, w] storage order
    Pose {
        translation: [t.x, t.y, t.z],
        rotation: [q.x, q.y, q.z, q.w],
    }
}

/// The JSON of a stored grasp at `rank`, moved from the object frame into the world by
/// `world ← object` when given: the grasp pose, every contact (point and normal) and every
/// stored superellipsoid body.
pub fn grasp_json(
    rank: usize,
    grasp: &Grasp,
    hand: &HandModel,
    world: Option<&Isometry3<f64>>,
) -> GraspJson {
    let mut j = GraspJson::from_grasp(rank, grasp, hand);
    // The service's sign convention (w ≥ 0), so both paths print the same quaternion.
    j.pose.rotation = ipc::canonical_quaternion(j.pose.rotation);
    if let Some(w) = world {
        j.pose = from_iso(&(w * to_iso(&j.pose)));
        j.pose.rotation = ipc::canonical_quaternion(j.pose.rotation);
        for c in &mut j.contacts {
            let p = w * Point3::from(c.point);
            let n = w.rotation * Vector3::from(c.normal);
            c.point = [p.x, p.y, p.z];
            c.normal = [n.x, n.y, n.z];
        }
        for b in &mut j.bodies {
            b.pose = from_iso(&(w * to_iso(&b.pose)));
        }
    }
    j
}

/// The reply JSON of `og` with the given grasps: the frame is the object's, or `"world"`
/// under an object pose. `generation` and `store_id` are the store's (the hyphenated UUID;
/// `graspdb query --via-service` has checked the service answered from the same).
pub fn grasps_json(og: &ObjectGrasps, world: bool, grasps: Vec<GraspJson>) -> GraspsJson {
    GraspsJson {
        object: og.object.name.clone(),
        object_scale: og.object.object_scale,
        hand: og.hand.name.clone(),
        generation: Some(og.generation),
        store_id: store_id_json(&og.store_id.0),
        frame_id: if world {
            "world".to_string()
        } else {
            og.object.name.clone()
        },
        hand_base_link: og.hand.root.clone(),
        grasps,
    }
}

/// A store identity as JSON prints it: the hyphenated UUID, or `None` for the all-zero id of
/// a source that has none.
pub fn store_id_json(id: &[u8; 16]) -> Option<String> {
    id.iter().any(|&b| b != 0).then(|| StoreId(*id).to_string())
}

/// Grasps in rank order without a store (`plan`, `export --mesh`): the same order as
/// [`rank`] with no filter.
pub fn rank_grasps(grasps: &mut [Grasp]) {
    graspdb_schema::grasp::rank_grasps(grasps);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_names_suggest_typos_and_list_all_otherwise() {
        let names: Vec<String> = ["demo_mug", "demo_box", "bottle"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let h = close_names("demo_mgu", &names);
        assert!(
            h.starts_with("did you mean") && h.contains("demo_mug"),
            "{h}"
        );
        let h = close_names("zzzzzzzzzz", &names);
        assert!(h.starts_with("objects:") && h.contains("bottle"), "{h}");
    }

    #[test]
    fn edit_distance_is_levenshtein() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("abc", "abc"), 0);
    }
}
