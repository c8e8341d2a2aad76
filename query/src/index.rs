//! The in-memory grasp index of one store generation.
//!
//! Grasps are grouped per (object, hand) in one flat array, each group presorted "quality
//! first": stable grasps before unstable ones, then ε descending, then Ds ascending, then the
//! store order (so the order is total and deterministic). A query walks its group in that order,
//! tests the filters on precomputed fields and stops after k hits: no allocation, no sorting at
//! query time. Name lookups are binary searches over sorted names.
//!
//! **Approach direction.** A grasp's approach direction is the direction the hand travels
//! toward the object: the hand model's contact-zone palmar direction (`ContactZone::palmar`,
//! given in the contact-zone link's frame), carried through the forward kinematics of the
//! grasp's joint values to the hand root frame, then through the grasp pose to the object frame
//! (precomputed here), and through the request's object pose to the world (at query time, by
//! mapping the cone axis into the object frame instead, which costs one rotation per query).

use graspdb_schema::hand::HandModel;
use graspdb_schema::Grasp;
use graspdb_store::reader::{self, DefaultHand};
use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector3};
use std::ops::Range;

/// An object as the index needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectInfo {
    pub name: String,
    /// The scale the build applied (design.md `object_scale`).
    pub object_scale: f64,
}

/// All grasps of one (object, hand) pair, every preshape.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSet {
    pub object: String,
    pub hand: String,
    pub grasps: Vec<Grasp>,
}

/// What an index is built from: one store generation, or any other source (tests, the UDS
/// baseline). `graspdb_store::Store` is read into this by [`crate::source`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IndexInput {
    pub generation: u64,
    /// The identity (UUID bytes) of the store the generation belongs to; all zero for a source
    /// without one. Every reply carries it beside the generation (docs/protocol.md `store_id`).
    pub store_id: [u8; 16],
    pub hands: Vec<HandModel>,
    pub objects: Vec<ObjectInfo>,
    pub sets: Vec<GraspSet>,
    /// (object, hand) pairs whose stored grasps failed to decode: they are refused by
    /// [`GraspIndex::select`] with [`LookupError::DamagedGrasps`], never served in part.
    pub damaged: Vec<DamagedPair>,
    /// Hands whose stored model failed to decode: every query naming one (or defaulting to
    /// one) is refused with [`LookupError::DamagedHand`], and their grasps are not indexed.
    pub damaged_hands: Vec<RefusedRecord>,
    /// Objects whose stored record failed to decode: every query of one is refused with
    /// [`LookupError::DamagedObject`], and their grasps are not indexed.
    pub damaged_objects: Vec<RefusedRecord>,
}

/// A hand or object that readers refuse because its stored record is damaged: its name as
/// shown ([`reader::shown_name`]) and why (the store's error, naming the tree, the key and the
/// generation file). Ordered by name, then reason.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct RefusedRecord {
    pub name: String,
    pub reason: String,
}

impl From<reader::DamagedNamed> for RefusedRecord {
    fn from(d: reader::DamagedNamed) -> RefusedRecord {
        RefusedRecord {
            name: reader::shown_name(d.name),
            reason: d.reason,
        }
    }
}

/// An (object, hand) pair with a damaged grasp record, and why (the store's error, naming the
/// tree and key).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DamagedPair {
    pub object: String,
    pub hand: String,
    pub reason: String,
}

impl From<reader::DamagedGraspSet> for DamagedPair {
    fn from(d: reader::DamagedGraspSet) -> DamagedPair {
        DamagedPair {
            object: reader::shown_name(d.object),
            hand: reader::shown_name(d.hand),
            reason: d.reason,
        }
    }
}

/// Why an index could not be built. Each variant names the record at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IndexError {
    #[error("hand `{hand}`: {reason}")]
    Hand { hand: String, reason: String },
    #[error("grasps of ({object}, {hand}): no such {what}")]
    Dangling {
        object: String,
        hand: String,
        what: &'static str,
    },
    #[error("grasp {grasp} of ({object}, {hand}): {reason}")]
    Grasp {
        object: String,
        hand: String,
        grasp: usize,
        reason: String,
    },
    #[error("duplicate {what} `{name}`")]
    Duplicate { what: &'static str, name: String },
}

/// Why a query names nothing the index holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LookupError {
    #[error("unknown object")]
    UnknownObject,
    #[error("unknown hand")]
    UnknownHand,
    #[error("unknown preshape for this hand")]
    UnknownPreshape,
    #[error("the stored grasps of this object and hand are damaged (checksum); rebuild the store")]
    DamagedGrasps,
    #[error("the stored model of this hand is damaged (checksum); rebuild the store")]
    DamagedHand,
    #[error("the stored record of this object is damaged (checksum); rebuild the store")]
    DamagedObject,
}

impl LookupError {
    /// Which record is damaged, for the damaged variants.
    pub fn damaged_record(self) -> Option<graspdb_schema::ipc::DamagedRecord> {
        use graspdb_schema::ipc::DamagedRecord;
        match self {
            LookupError::DamagedGrasps => Some(DamagedRecord::Grasps),
            LookupError::DamagedHand => Some(DamagedRecord::Hand),
            LookupError::DamagedObject => Some(DamagedRecord::Object),
            _ => None,
        }
    }
}

/// One grasp, laid out for filtering.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Index into the hand's preshapes.
    pub preshape: u32,
    pub stable: bool,
    pub epsilon: f64,
    pub dissimilarity: f64,
    /// Object ← hand root.
    pub pose: Isometry3<f64>,
    /// Unit approach direction in the object frame (module doc).
    pub approach: Vector3<f64>,
    pub contact_count: u32,
    /// Position of the grasp in its `GraspSet::grasps` (to find the full stored record).
    pub source: u32,
    /// The wire id (`graspdb_schema::ipc::grasp_id`): preshape index and the grasp's position
    /// among its preshape's grasps in the set (which is its position in that preshape's stored
    /// list, since the store's per-preshape lists are concatenated in order).
    pub grasp_id: u64,
    joints: Range<u32>,
}

/// A hand as the index needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct HandEntry {
    pub name: String,
    /// The hand's joint order.
    pub joint_names: Vec<String>,
    /// Preshape names in the hand's order; `Entry::preshape` indexes this.
    pub preshapes: Vec<String>,
    /// The whole model (joint limits and couplings, links, root) for hand descriptions.
    pub model: HandModel,
}

#[derive(Debug, Clone, PartialEq)]
struct ObjectEntry {
    info: ObjectInfo,
    /// (hand index, range into `entries`), sorted by hand index.
    groups: Vec<(u32, Range<u32>)>,
}

/// The index of one generation (immutable once built; share it behind an `Arc`).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspIndex {
    generation: u64,
    store_id: [u8; 16],
    hands: Vec<HandEntry>,
    objects: Vec<ObjectEntry>,
    entries: Vec<Entry>,
    joints: Vec<f64>,
    /// Sorted by (object, hand).
    damaged: Vec<DamagedPair>,
    /// Sorted by name.
    damaged_hands: Vec<RefusedRecord>,
    /// Sorted by name.
    damaged_objects: Vec<RefusedRecord>,
}

/// A query, in the index's own terms (f64, nalgebra).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Query<'a> {
    pub object: &'a str,
    /// `None` = the default hand (the first by name).
    pub hand: Option<&'a str>,
    /// `None` = every preshape.
    pub preshape: Option<&'a str>,
    pub stable_only: bool,
    /// Keep grasps with ε ≥ this (−∞ for no minimum).
    pub min_epsilon: f64,
    /// World ← object.
    pub object_pose: Isometry3<f64>,
    /// Unit axis in the world and the cone half-angle (rad).
    pub approach: Option<(Vector3<f64>, f64)>,
}

impl<'a> Query<'a> {
    /// The best grasps of `object` for the default hand, unfiltered, object at the origin.
    pub fn new(object: &'a str) -> Query<'a> {
        Query {
            object,
            hand: None,
            preshape: None,
            stable_only: false,
            min_epsilon: f64::NEG_INFINITY,
            object_pose: Isometry3::identity(),
            approach: None,
        }
    }
}

/// The grasps of one (object, hand) group that pass a query's filters, in quality order.
#[derive(Debug, Clone)]
pub struct Selection<'i> {
    index: &'i GraspIndex,
    hand: &'i HandEntry,
    object: &'i ObjectInfo,
    group: &'i [Entry],
    preshape: Option<u32>,
    stable_only: bool,
    min_epsilon: f64,
    /// Cone axis in the object frame and cos(half-angle).
    cone: Option<(Vector3<f64>, f64)>,
    object_pose: Isometry3<f64>,
}

impl<'i> Selection<'i> {
    /// The passing entries, best first (no allocation).
    pub fn iter(&self) -> impl Iterator<Item = &'i Entry> + '_ {
        self.group.iter().filter(move |e| self.passes(e))
    }

    fn passes(&self, e: &Entry) -> bool {
        if self.stable_only && !e.stable {
            return false;
        }
        if e.epsilon < self.min_epsilon {
            return false;
        }
        if let Some(p) = self.preshape {
            if e.preshape != p {
                return false;
            }
        }
        if let Some((axis, cos)) = self.cone {
            if e.approach.dot(&axis) < cos {
                return false;
            }
        }
        true
    }

    pub fn hand(&self) -> &'i HandEntry {
        self.hand
    }

    pub fn object(&self) -> &'i ObjectInfo {
        self.object
    }

    /// The joint values of an entry of this selection, in the hand's joint order.
    pub fn joints(&self, e: &Entry) -> &'i [f64] {
        self.index.joints_of(e)
    }

    /// World ← hand root of an entry (object pose ∘ grasp pose).
    pub fn world_pose(&self, e: &Entry) -> Isometry3<f64> {
        self.object_pose * e.pose
    }

    /// Unit approach direction of an entry in the world (module doc).
    pub fn world_approach(&self, e: &Entry) -> Vector3<f64> {
        self.object_pose.rotation * e.approach
    }

    /// Store generation the selection comes from.
    pub fn generation(&self) -> u64 {
        self.index.generation
    }
}

/// Quality order ([`graspdb_schema::grasp::quality_order`], the one ranking every command
/// uses: stable first, ε descending, Ds ascending), then store order.
fn quality_order(a: &Entry, b: &Entry) -> std::cmp::Ordering {
    graspdb_schema::grasp::quality_order(
        (a.stable, a.epsilon, a.dissimilarity),
        (b.stable, b.epsilon, b.dissimilarity),
    )
    .then(a.source.cmp(&b.source))
}

/// (joint index, joint origin rotation, unit rotation axis or `None` when the joint does not
/// rotate).
type ChainJoint = (usize, UnitQuaternion<f64>, Option<Unit<Vector3<f64>>>);

/// The kinematic chain from the hand root to the contact-zone link, for the palmar direction.
struct PalmarChain {
    /// Root first.
    chain: Vec<ChainJoint>,
    /// Palmar direction in the contact-zone link frame (unit).
    palmar: Vector3<f64>,
}

impl PalmarChain {
    fn new(hand: &HandModel) -> Result<PalmarChain, IndexError> {
        let err = |reason: String| IndexError::Hand {
            hand: hand.name.clone(),
            reason,
        };
        let p = hand.contact_zone.palmar;
        let palmar = Vector3::new(p[0], p[1], p[2]);
        let n = palmar.norm();
        if !n.is_finite() || n < 1e-12 {
            return Err(err("contact_zone.palmar: zero or not finite".into()));
        }
        let mut chain = Vec::new();
        let mut link = hand.contact_zone.link.as_str();
        // Each step climbs one joint; more steps than joints means a cycle.
        for _ in 0..=hand.joints.len() {
            if link == hand.root {
                chain.reverse();
                return Ok(PalmarChain {
                    chain,
                    palmar: palmar / n,
                });
            }
            let Some((ji, joint)) = hand
                .joints
                .iter()
                .enumerate()
                .find(|(_, j)| j.child == link)
            else {
                return Err(err(format!(
                    "contact_zone.link `{link}` is not connected to the root `{}`",
                    hand.root
                )));
            };
            let q = joint
                .origin
                .to_isometry()
                .ok_or_else(|| err(format!("joints.{}.origin: not a valid pose", joint.name)))?
                .rotation;
            let a = Vector3::new(joint.axis[0], joint.axis[1], joint.axis[2]);
            let axis = Unit::try_new(a, 1e-12)
                .ok_or_else(|| err(format!("joints.{}.axis: zero", joint.name)))?;
            // A prismatic or fixed joint does not turn the palmar direction.
            let turns = joint.kind == graspdb_schema::JointType::Revolute;
            chain.push((ji, q, turns.then_some(axis)));
            link = joint.parent.as_str();
        }
        Err(err("the joint tree has a cycle".into()))
    }

    /// Palmar direction in the hand root frame for the given joint values.
    fn direction(&self, joints: &[f64]) -> Option<Vector3<f64>> {
        let mut r = UnitQuaternion::identity();
        for (ji, origin, axis) in &self.chain {
            let q = *joints.get(*ji)?;
            r *= origin;
            if let Some(axis) = axis {
                r *= UnitQuaternion::from_axis_angle(axis, q);
            }
        }
        Some(r * self.palmar)
    }
}

impl GraspIndex {
    /// Builds the index (see the module doc for the order and the approach direction).
    pub fn build(input: IndexInput) -> Result<GraspIndex, IndexError> {
        let IndexInput {
            generation,
            store_id,
            mut hands,
            mut objects,
            sets,
            mut damaged,
            mut damaged_hands,
            mut damaged_objects,
        } = input;
        damaged.sort_by(|a, b| (&a.object, &a.hand).cmp(&(&b.object, &b.hand)));
        damaged_hands.sort_by(|a, b| a.name.cmp(&b.name));
        damaged_objects.sort_by(|a, b| a.name.cmp(&b.name));
        // A pair with one damaged preshape record is dropped whole: a partial ranking would
        // look complete to the robot, and `source` positions would shift.
        let is_damaged = |object: &str, hand: &str| {
            damaged
                .binary_search_by(|d| (d.object.as_str(), d.hand.as_str()).cmp(&(object, hand)))
                .is_ok()
        };
        let sets: Vec<GraspSet> = sets
            .into_iter()
            .filter(|s| !is_damaged(&s.object, &s.hand))
            .filter(|s| !damaged_hands.iter().any(|h| h.name == s.hand))
            .filter(|s| !damaged_objects.iter().any(|o| o.name == s.object))
            .collect();
        hands.sort_by(|a, b| a.name.cmp(&b.name));
        objects.sort_by(|a, b| a.name.cmp(&b.name));
        for w in hands.windows(2) {
            if w[0].name == w[1].name {
                return Err(IndexError::Duplicate {
                    what: "hand",
                    name: w[0].name.clone(),
                });
            }
        }
        for w in objects.windows(2) {
            if w[0].name == w[1].name {
                return Err(IndexError::Duplicate {
                    what: "object",
                    name: w[0].name.clone(),
                });
            }
        }
        let chains = hands
            .iter()
            .map(PalmarChain::new)
            .collect::<Result<Vec<_>, _>>()?;
        let hand_entries: Vec<HandEntry> = hands
            .iter()
            .map(|h| HandEntry {
                name: h.name.clone(),
                joint_names: h.joints.iter().map(|j| j.name.clone()).collect(),
                preshapes: h.preshapes.iter().map(|p| p.name.clone()).collect(),
                model: h.clone(),
            })
            .collect();
        let mut object_entries: Vec<ObjectEntry> = objects
            .into_iter()
            .map(|info| ObjectEntry {
                info,
                groups: Vec::new(),
            })
            .collect();

        let mut entries = Vec::new();
        let mut joints = Vec::new();
        for set in sets {
            let dangling = |what| IndexError::Dangling {
                object: set.object.clone(),
                hand: set.hand.clone(),
                what,
            };
            let oi = object_entries
                .binary_search_by(|o| o.info.name.as_str().cmp(&set.object))
                .map_err(|_| dangling("object"))?;
            let hi = hand_entries
                .binary_search_by(|h| h.name.as_str().cmp(&set.hand))
                .map_err(|_| dangling("hand"))?;
            let (hand, chain) = (&hand_entries[hi], &chains[hi]);
            let oe = &mut object_entries[oi];
            if oe.groups.iter().any(|(h, _)| *h as usize == hi) {
                return Err(IndexError::Duplicate {
                    what: "grasp set",
                    name: format!("({}, {})", set.object, set.hand),
                });
            }
            let start = entries.len();
            let mut per_preshape = vec![0u32; hand.preshapes.len()];
            for (gi, g) in set.grasps.iter().enumerate() {
                let bad = |reason: String| IndexError::Grasp {
                    object: set.object.clone(),
                    hand: set.hand.clone(),
                    grasp: gi,
                    reason,
                };
                let preshape = hand
                    .preshapes
                    .iter()
                    .position(|p| *p == g.preshape)
                    .ok_or_else(|| bad(format!("unknown preshape `{}`", g.preshape)))?;
                if g.joints.len() != hand.joint_names.len() {
                    return Err(bad(format!(
                        "{} joint values for {} joints",
                        g.joints.len(),
                        hand.joint_names.len()
                    )));
                }
                if !g.joints.iter().all(|v| v.is_finite()) {
                    return Err(bad("joint values not finite".into()));
                }
                if !g.epsilon.is_finite() || !g.dissimilarity.is_finite() {
                    return Err(bad("ε or Ds not finite".into()));
                }
                let pose = g
                    .pose
                    .to_isometry()
                    .ok_or_else(|| bad("pose not finite or not a unit quaternion".into()))?;
                let palmar = chain
                    .direction(&g.joints)
                    .ok_or_else(|| bad("joint values missing for the palmar chain".into()))?;
                let position = per_preshape.get_mut(preshape).map_or(0, |n| {
                    *n += 1;
                    *n - 1
                });
                let j0 = joints.len() as u32;
                joints.extend_from_slice(&g.joints);
                entries.push(Entry {
                    preshape: preshape as u32,
                    stable: g.is_stable(),
                    epsilon: g.epsilon,
                    dissimilarity: g.dissimilarity,
                    pose,
                    approach: (pose.rotation * palmar).normalize(),
                    contact_count: g.contacts.len() as u32,
                    source: gi as u32,
                    grasp_id: graspdb_schema::ipc::grasp_id(preshape as u32, position),
                    joints: j0..joints.len() as u32,
                });
            }
            entries[start..].sort_by(quality_order);
            oe.groups
                .push((hi as u32, start as u32..entries.len() as u32));
        }
        for o in &mut object_entries {
            o.groups.sort_by_key(|(h, _)| *h);
        }
        Ok(GraspIndex {
            generation,
            store_id,
            hands: hand_entries,
            objects: object_entries,
            entries,
            joints,
            damaged,
            damaged_hands,
            damaged_objects,
        })
    }

    /// The (object, hand) pairs refused because their stored grasps are damaged.
    pub fn damaged(&self) -> &[DamagedPair] {
        &self.damaged
    }

    /// The hands refused because their stored model is damaged, by name.
    pub fn damaged_hands(&self) -> &[RefusedRecord] {
        &self.damaged_hands
    }

    /// The objects refused because their stored record is damaged, by name.
    pub fn damaged_objects(&self) -> &[RefusedRecord] {
        &self.damaged_objects
    }

    /// Whether the hand `name` names (`None` = the default hand, the first by name over every
    /// stored hand) is one whose model is damaged. A default-hand query is refused rather than
    /// given the next hand ([`reader::default_hand`], the rule the CLI follows too).
    pub fn hand_is_damaged(&self, name: Option<&str>) -> bool {
        match name {
            Some(n) => self
                .damaged_hands
                .binary_search_by(|h| h.name.as_str().cmp(n))
                .is_ok(),
            None => {
                reader::default_hand(
                    self.hands.first().map(|h| h.name.as_str()),
                    self.damaged_hands.first().map(|h| h.name.as_str()),
                ) == DefaultHand::Damaged
            }
        }
    }

    /// Store generation this index was built from.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Identity (UUID bytes) of the store this index was built from; all zero when the source
    /// has none.
    pub fn store_id(&self) -> [u8; 16] {
        self.store_id
    }

    /// Hands, sorted by name.
    pub fn hands(&self) -> &[HandEntry] {
        &self.hands
    }

    /// A hand by name (`None` = the default hand, the first by name).
    pub fn hand(&self, name: Option<&str>) -> Option<&HandEntry> {
        match name {
            Some(n) => self
                .hands
                .binary_search_by(|h| h.name.as_str().cmp(n))
                .ok()
                .and_then(|i| self.hands.get(i)),
            None => self.hands.first(),
        }
    }

    /// Objects, sorted by name.
    pub fn objects(&self) -> impl Iterator<Item = &ObjectInfo> {
        self.objects.iter().map(|o| &o.info)
    }

    /// Total number of grasps indexed.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no grasp is indexed.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    fn joints_of(&self, e: &Entry) -> &[f64] {
        self.joints
            .get(e.joints.start as usize..e.joints.end as usize)
            .unwrap_or(&[])
    }

    /// Resolves a query's names and prepares its filters (no allocation).
    pub fn select(&self, q: &Query<'_>) -> Result<Selection<'_>, LookupError> {
        let object = self
            .objects
            .binary_search_by(|o| o.info.name.as_str().cmp(q.object))
            .ok()
            .and_then(|i| self.objects.get(i))
            .ok_or_else(|| {
                let damaged = self
                    .damaged_objects
                    .binary_search_by(|o| o.name.as_str().cmp(q.object))
                    .is_ok();
                if damaged {
                    LookupError::DamagedObject
                } else {
                    LookupError::UnknownObject
                }
            })?;
        if self.hand_is_damaged(q.hand) {
            return Err(LookupError::DamagedHand);
        }
        let hi = match q.hand {
            Some(name) => self
                .hands
                .binary_search_by(|h| h.name.as_str().cmp(name))
                .map_err(|_| LookupError::UnknownHand)?,
            None => 0,
        };
        let hand = self.hands.get(hi).ok_or(LookupError::UnknownHand)?;
        if !self.damaged.is_empty()
            && self
                .damaged
                .binary_search_by(|d| {
                    (d.object.as_str(), d.hand.as_str()).cmp(&(q.object, hand.name.as_str()))
                })
                .is_ok()
        {
            return Err(LookupError::DamagedGrasps);
        }
        // A known hand without grasps for this object is an empty answer, not an unknown hand.
        let range = object
            .groups
            .iter()
            .find(|(h, _)| *h as usize == hi)
            .map_or(0..0, |(_, r)| r.start as usize..r.end as usize);
        let group = self.entries.get(range).unwrap_or(&[]);
        let preshape = match q.preshape {
            Some(name) => Some(
                hand.preshapes
                    .iter()
                    .position(|p| p == name)
                    .ok_or(LookupError::UnknownPreshape)? as u32,
            ),
            None => None,
        };
        // The cone test is done in the object frame: rotate the world axis once per query.
        let cone = q.approach.map(|(axis, angle)| {
            let axis_obj = q.object_pose.rotation.inverse() * axis.normalize();
            (axis_obj, angle.cos())
        });
        Ok(Selection {
            index: self,
            hand,
            object: &object.info,
            group,
            preshape,
            stable_only: q.stable_only,
            min_epsilon: q.min_epsilon,
            cone,
            object_pose: q.object_pose,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The test records' two-link hand (`palm` and `finger`, joined by `j0`) named `name`,
    /// with preshapes "wide" and "narrow", turned so that `j0` is about z and the contact zone's
    /// palmar direction is +x of the finger frame: with j0 = q the palmar direction in the root
    /// frame is (cos q, sin q, 0).
    pub(crate) fn test_hand(name: &str) -> HandModel {
        let mut hand = graspdb_test_records::duo_hand(&["wide", "narrow"]);
        hand.name = name.into();
        hand.joints[0].axis = [0.0, 0.0, 1.0];
        hand.contact_zone.palmar = [1.0, 0.0, 0.0];
        hand
    }

    /// A grasp of `preshape` with quality (ε, Ds) = (`eps`, `ds`), stable by the one rule, and
    /// `j0` = `q`.
    pub(crate) fn grasp(preshape: &str, eps: f64, ds: f64, q: f64) -> Grasp {
        let stable = graspdb_schema::grasp::is_stable(eps);
        Grasp {
            joints: vec![q],
            ..graspdb_test_records::grasp(preshape, stable, eps, ds)
        }
    }

    pub(crate) fn input(grasps: Vec<Grasp>) -> IndexInput {
        IndexInput {
            generation: 3,
            store_id: [7; 16],
            hands: vec![test_hand("sah")],
            objects: vec![ObjectInfo {
                name: "mug".into(),
                object_scale: 1.0,
            }],
            sets: vec![GraspSet {
                object: "mug".into(),
                hand: "sah".into(),
                grasps,
            }],
            damaged: vec![],
            damaged_hands: vec![],
            damaged_objects: vec![],
        }
    }

    /// The stored positions (`source`) of what `q` selects, in the selection's order.
    fn ids(idx: &GraspIndex, q: &Query<'_>) -> Vec<u32> {
        idx.select(q).unwrap().iter().map(|e| e.source).collect()
    }

    /// Five grasps of (mug, sah) for the order and filter tests: two unstable (ε 0 and < 0),
    /// two stable "wide" ones tied on ε, one stable "narrow" one with the largest ε.
    fn five_grasps() -> GraspIndex {
        GraspIndex::build(input(vec![
            grasp("wide", 0.0, 0.1, 0.0),
            grasp("wide", 0.2, 0.5, 0.0),
            grasp("wide", 0.2, 0.3, 0.0),
            grasp("narrow", 0.5, 0.9, 0.0),
            grasp("wide", -0.1, 0.0, 0.0),
        ]))
        .unwrap()
    }

    #[test]
    fn order_is_stable_first_then_epsilon_then_dissimilarity() {
        assert_eq!(ids(&five_grasps(), &Query::new("mug")), vec![3, 2, 1, 0, 4]);
    }

    /// What broke: a grasp with ε = 1.3e-4 was reported stable (the rule was ε > 0), though
    /// it is not force closure. A record flagged stable with ε under the floor (written by a
    /// build with the old rule) is neither ranked with the stable grasps nor passed by
    /// `stable_only`.
    #[test]
    fn a_record_flagged_stable_with_epsilon_under_the_floor_is_not_stable() {
        let mut old = grasp("wide", 1.3e-4, 0.0, 0.0);
        old.stable = true;
        let idx = GraspIndex::build(input(vec![
            old,
            grasp("wide", 2e-3, 0.9, 0.0),
            grasp("wide", 0.0, 0.1, 0.0),
        ]))
        .unwrap();
        let mut q = Query::new("mug");
        assert_eq!(ids(&idx, &q), vec![1, 0, 2]);
        q.stable_only = true;
        assert_eq!(ids(&idx, &q), vec![1]);
    }

    #[test]
    fn filters_stable_epsilon_preshape() {
        let idx = five_grasps();
        let mut q = Query::new("mug");
        q.stable_only = true;
        assert_eq!(ids(&idx, &q), vec![3, 2, 1]);
        q.min_epsilon = 0.3;
        assert_eq!(ids(&idx, &q), vec![3]);
        q.min_epsilon = f64::NEG_INFINITY;
        q.preshape = Some("wide");
        assert_eq!(ids(&idx, &q), vec![2, 1]);
        q.stable_only = false;
        assert_eq!(ids(&idx, &q), vec![2, 1, 0, 4]);
        q.preshape = Some("nope");
        assert_eq!(idx.select(&q).err(), Some(LookupError::UnknownPreshape));
        q.preshape = None;
        q.hand = Some("barrett");
        assert_eq!(idx.select(&q).err(), Some(LookupError::UnknownHand));
        assert_eq!(
            idx.select(&Query::new("cup")).err(),
            Some(LookupError::UnknownObject)
        );
    }

    #[test]
    fn approach_cone_uses_palmar_direction_in_world() {
        // j0 = 0: palmar along +x of the hand; j0 = π/2: along +y.
        let idx = GraspIndex::build(input(vec![
            grasp("wide", 0.3, 0.1, 0.0),
            grasp("wide", 0.2, 0.1, std::f64::consts::FRAC_PI_2),
        ]))
        .unwrap();
        let mut q = Query::new("mug");
        q.approach = Some((Vector3::x(), 0.1));
        assert_eq!(ids(&idx, &q), vec![0]);
        q.approach = Some((Vector3::y(), 0.1));
        assert_eq!(ids(&idx, &q), vec![1]);
        // Rotate the object by +90° about z: the hand's +x becomes the world's +y.
        q.object_pose = Isometry3::rotation(Vector3::z() * std::f64::consts::FRAC_PI_2);
        assert_eq!(ids(&idx, &q), vec![0]);
        // A cone of π passes everything.
        q.approach = Some((Vector3::y(), std::f64::consts::PI));
        assert_eq!(ids(&idx, &q), vec![0, 1]);
    }

    #[test]
    fn world_pose_composes_object_pose_and_grasp_pose() {
        let mut g = grasp("wide", 0.3, 0.1, 0.0);
        g.pose.translation = [0.1, 0.0, 0.0];
        let idx = GraspIndex::build(input(vec![g])).unwrap();
        let mut q = Query::new("mug");
        q.object_pose = Isometry3::new(
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::z() * std::f64::consts::FRAC_PI_2,
        );
        let sel = idx.select(&q).unwrap();
        let e = sel.iter().next().unwrap();
        let t = sel.world_pose(e).translation.vector;
        // Hand at +0.1 x in the object, object rotated 90° about z: hand at (1, 2.1, 3).
        assert!((t - Vector3::new(1.0, 2.1, 3.0)).norm() < 1e-12);
    }

    #[test]
    fn bad_records_are_named() {
        let mut g = grasp("wide", 0.3, 0.1, 0.0);
        g.joints.push(0.0);
        let e = GraspIndex::build(input(vec![grasp("wide", 0.1, 0.1, 0.0), g])).unwrap_err();
        assert!(matches!(e, IndexError::Grasp { grasp: 1, .. }), "{e}");
        let mut inp = input(vec![]);
        inp.sets[0].hand = "other".into();
        assert!(matches!(
            GraspIndex::build(inp).unwrap_err(),
            IndexError::Dangling { what: "hand", .. }
        ));
        let mut inp = input(vec![]);
        inp.hands[0].contact_zone.link = "nowhere".into();
        assert!(matches!(
            GraspIndex::build(inp).unwrap_err(),
            IndexError::Hand { .. }
        ));
    }

    proptest! {
        /// Whatever the grasps, the selection is exactly the filtered set in quality order.
        #[test]
        fn selection_equals_filter_then_sort(
            gs in prop::collection::vec((-1.0f64..1.0, 0.0f64..1.0, -3.0f64..3.0, any::<bool>()), 0..40),
            stable_only in any::<bool>(),
            min_eps in -1.0f64..1.0,
        ) {
            let grasps: Vec<Grasp> = gs.iter().map(|&(e, d, q, w)| {
                grasp(if w { "wide" } else { "narrow" }, e, d, q)
            }).collect();
            let idx = GraspIndex::build(input(grasps.clone())).unwrap();
            let mut q = Query::new("mug");
            q.stable_only = stable_only;
            q.min_epsilon = min_eps;
            let got: Vec<u32> = idx.select(&q).unwrap().iter().map(|e| e.source).collect();
            let mut want: Vec<(usize, &Grasp)> = grasps.iter().enumerate()
                .filter(|(_, g)| (!stable_only || g.stable) && g.epsilon >= min_eps)
                .collect();
            want.sort_by(|(ia, a), (ib, b)| b.stable.cmp(&a.stable)
                .then(b.epsilon.total_cmp(&a.epsilon))
                .then(a.dissimilarity.total_cmp(&b.dissimilarity))
                .then(ia.cmp(ib)));
            let want: Vec<u32> = want.into_iter().map(|(i, _)| i as u32).collect();
            prop_assert_eq!(got, want);
        }
    }

    #[test]
    fn a_damaged_pair_is_refused_whole_and_other_pairs_are_served() {
        let mut inp = input(vec![grasp("wide", 0.2, 0.5, 0.0)]);
        inp.objects.push(ObjectInfo {
            name: "cup".into(),
            object_scale: 1.0,
        });
        inp.sets.push(GraspSet {
            object: "cup".into(),
            hand: "sah".into(),
            grasps: vec![grasp("narrow", 0.1, 0.4, 0.0)],
        });
        inp.damaged.push(DamagedPair {
            object: "cup".into(),
            hand: "sah".into(),
            reason: "grasps (\"cup\", \"sah\", \"wide\"): checksum mismatch".into(),
        });
        let idx = GraspIndex::build(inp).unwrap();
        assert_eq!(
            idx.len(),
            1,
            "the damaged pair's intact preshape is not indexed"
        );
        assert_eq!(idx.damaged().len(), 1);
        assert_eq!(
            idx.select(&Query::new("cup")).err(),
            Some(LookupError::DamagedGrasps)
        );
        assert_eq!(idx.select(&Query::new("mug")).unwrap().iter().count(), 1);
    }

    /// Adds a copy of `inp`'s first grasp set for (object, hand), and returns the damage of the
    /// record `name` of `tree` that a store would report.
    fn copy_of_first_set(
        inp: &mut IndexInput,
        object: &str,
        hand: &str,
        tree: &str,
        name: &str,
    ) -> RefusedRecord {
        let set = GraspSet {
            object: object.into(),
            hand: hand.into(),
            ..inp.sets[0].clone()
        };
        inp.sets.push(set);
        RefusedRecord {
            name: name.into(),
            reason: format!("corrupt record in tree `{tree}` at key ({name:?}): checksum mismatch"),
        }
    }

    /// The index of one (mug, sah) grasp plus a grasp of (object, hand) whose `tree` record
    /// (`hands`: the hand's, `objects`: the object's) is damaged; checked to index only the
    /// intact grasp.
    fn index_with_a_damaged(object: &str, hand: &str, tree: &str) -> GraspIndex {
        let mut inp = input(vec![grasp("wide", 0.2, 0.5, 0.0)]);
        let name = if tree == "hands" { hand } else { object };
        let damage = copy_of_first_set(&mut inp, object, hand, tree, name);
        match tree {
            "hands" => inp.damaged_hands.push(damage),
            _ => inp.damaged_objects.push(damage),
        }
        let idx = GraspIndex::build(inp).unwrap();
        assert_eq!(
            idx.len(),
            1,
            "the damaged {tree} record's grasps are not indexed"
        );
        idx
    }

    /// Regression: a damaged hand record used to fail the whole load; now its grasps are left
    /// out and every query naming it, or defaulting to it, is refused as damaged.
    #[test]
    fn a_damaged_hand_is_refused_by_name_and_as_default_and_other_hands_are_served() {
        // "duo" sorts before "sah": it would be the default hand.
        let idx = index_with_a_damaged("mug", "duo", "hands");
        assert_eq!(idx.damaged_hands().len(), 1);
        let by_name = Query {
            hand: Some("duo"),
            ..Query::new("mug")
        };
        assert_eq!(idx.select(&by_name).err(), Some(LookupError::DamagedHand));
        assert_eq!(
            idx.select(&Query::new("mug")).err(),
            Some(LookupError::DamagedHand),
            "the default hand is the damaged one: refused, not replaced by the next hand"
        );
        let sah = Query {
            hand: Some("sah"),
            ..Query::new("mug")
        };
        assert_eq!(idx.select(&sah).unwrap().iter().count(), 1);
        assert!(idx.hand_is_damaged(None));
        assert!(!idx.hand_is_damaged(Some("sah")));
    }

    /// Regression: a damaged object record used to fail the whole load; now its grasps are
    /// left out, every query of it is refused as damaged, and the other objects are served.
    #[test]
    fn a_damaged_object_is_refused_and_its_grasps_are_not_indexed() {
        // The damaged object's intact grasp record is in the input; its object is not.
        let idx = index_with_a_damaged("cup", "sah", "objects");
        assert_eq!(idx.damaged_objects().len(), 1);
        assert_eq!(
            idx.select(&Query::new("cup")).err(),
            Some(LookupError::DamagedObject)
        );
        assert_eq!(
            idx.select(&Query::new("plate")).err(),
            Some(LookupError::UnknownObject)
        );
        assert_eq!(idx.select(&Query::new("mug")).unwrap().iter().count(), 1);
    }
}
