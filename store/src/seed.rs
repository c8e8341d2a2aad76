//! What a new generation starts from: the records of the published generations that pass
//! the readers' verification, and nothing else.
//!
//! The source is the generation `CURRENT` names, or when that is missing or unreadable as a
//! whole, the newest one whose structure can be read ([`crate::reader`]); every record of it
//! is verified. When the source has damaged records, each damaged record's **unit** — an object (every per-object record of that name) or a
//! hand (its model and hand patches) — is taken whole from an older intact generation in
//! which that unit is provably the same (same keys, and every intact record of it byte-equal
//! to the source's). Otherwise the unit is left out and listed as unrecovered: the build must
//! rebuild it from its inputs, or [`crate::StoreWriter::commit`] refuses to publish.

use crate::gen_file::{self, GenFile};
use crate::generation;
use crate::identity::StoreId;
use crate::keys;
use crate::reader;
use crate::trees;
use crate::StoreError;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::Path;

/// The unit a record belongs to.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Unit {
    Object(String),
    Hand(String),
    /// The build metadata (rewritten by every build).
    Build,
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Unit::Object(n) => write!(f, "object `{n}`"),
            Unit::Hand(n) => write!(f, "hand `{n}`"),
            Unit::Build => f.write_str("the build metadata"),
        }
    }
}

/// The unit of a record of `tree` at `key`.
pub fn unit_of(tree: &str, key: &[u8]) -> Unit {
    let first = keys::decode(key).ok().and_then(|parts| {
        parts.into_iter().next().and_then(|p| match p {
            keys::OwnedKeyPart::Str(s) => Some(s),
            keys::OwnedKeyPart::U32(_) => None,
        })
    });
    let name = first.unwrap_or_else(|| keys::display(key));
    if tree == trees::BUILD {
        Unit::Build
    } else if tree == trees::HANDS || tree == trees::HAND_PATCHES {
        Unit::Hand(name)
    } else {
        Unit::Object(name)
    }
}

/// What to seed a new generation with.
#[derive(Debug, Default)]
pub struct SeedPlan {
    /// The generation the records come from (mostly).
    pub source: Option<u64>,
    pub store_id: Option<StoreId>,
    /// (tree, key, framed record), every one verified.
    pub records: Vec<(&'static str, Vec<u8>, Vec<u8>)>,
    /// The source's framed build metadata record, when intact.
    pub metadata: Option<Vec<u8>>,
    /// Damaged records in the source.
    pub dropped: usize,
    /// Units that no intact generation holds: the build must rebuild them.
    pub unrecovered: Vec<Unit>,
    /// What was repaired or found, for the log.
    pub notes: Vec<String>,
}

type UnitRecords<'a> = BTreeMap<(&'static str, &'a [u8]), &'a [u8]>;

fn unit_records<'a>(f: &'a GenFile, unit: &Unit) -> UnitRecords<'a> {
    let mut out = BTreeMap::new();
    for name in trees::ALL {
        for (k, v) in f.records(name) {
            if unit_of(name, k) == *unit {
                out.insert((name, k), v);
            }
        }
    }
    out
}

/// Plans the seed of a new generation of `dir` (`seed = false`: only the identity).
pub fn plan(dir: &Path, seed: bool) -> Result<SeedPlan, StoreError> {
    let (source, note) = match reader::choose_newest_readable(dir) {
        Ok(x) => x,
        Err(StoreError::NoGeneration { .. }) | Err(StoreError::NotFound { .. }) => {
            return Ok(SeedPlan::default())
        }
        Err(e) => return Err(e),
    };
    let mut plan = SeedPlan {
        source: Some(source.generation()),
        store_id: Some(source.header.store_id),
        notes: note.into_iter().collect(),
        ..SeedPlan::default()
    };
    if !seed {
        return Ok(plan);
    }
    let damaged_units: BTreeSet<Unit> = source
        .damaged
        .iter()
        .map(|d| unit_of(&d.tree, &d.raw_key))
        .collect();
    plan.dropped = source.damaged.len();
    // Older intact generations, newest first (read only when needed).
    let mut others: Vec<GenFile> = Vec::new();
    if !damaged_units.is_empty() {
        for g in generation::list_generations(dir)?.into_iter().rev() {
            if g == source.generation() {
                continue;
            }
            match GenFile::read(&gen_file::file_path(dir, g)) {
                Ok(f) if f.intact() && f.header.store_id == source.header.store_id => {
                    others.push(f)
                }
                _ => {}
            }
        }
    }
    let mut from_other: BTreeMap<Unit, usize> = BTreeMap::new();
    for unit in &damaged_units {
        if *unit == Unit::Build {
            continue;
        }
        let mine = unit_records(&source, unit);
        let found = others.iter().position(|o| {
            let theirs = unit_records(o, unit);
            theirs.keys().eq(mine.keys())
                && mine
                    .iter()
                    .all(|((t, k), v)| source.is_damaged(t, k) || theirs.get(&(*t, *k)) == Some(v))
        });
        match found {
            Some(i) => {
                plan.notes.push(format!(
                    "{unit} was damaged in generation {} and is taken from generation {}, where it is the same",
                    source.generation(),
                    others[i].generation()
                ));
                from_other.insert(unit.clone(), i);
            }
            None => {
                plan.notes.push(format!(
                    "{unit} is damaged in generation {} and no intact generation holds it: this build must rebuild it",
                    source.generation()
                ));
                plan.unrecovered.push(unit.clone());
            }
        }
    }
    for name in trees::ALL {
        for (k, v) in source.records(name) {
            if name == trees::BUILD {
                if k == trees::build_key(trees::KEY_METADATA).as_ref()
                    && !source.is_damaged(name, k)
                {
                    plan.metadata = Some(v.to_vec());
                }
                continue;
            }
            let unit = unit_of(name, k);
            if damaged_units.contains(&unit) {
                continue;
            }
            plan.records.push((name, k.to_vec(), v.to_vec()));
        }
    }
    for (unit, i) in from_other {
        for ((t, k), v) in unit_records(&others[i], &unit) {
            plan.records.push((t, k.to_vec(), v.to_vec()));
        }
    }
    Ok(plan)
}
