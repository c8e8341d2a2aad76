//! `--shard I/N`: a deterministic partition of the batch's objects, balanced by cost.
//!
//! Every shard computes the same assignment from the same inputs ([`assign`]): each object's
//! cost estimate is its welded vertex count × the preshapes built (the descriptors grow with
//! the vertices, matching and the final configuration with the preshapes), the objects are
//! taken largest first (ties by name) and each goes to the shard with the least cost so far
//! (ties: the lowest index) — the longest-processing-time rule, within 4/3 of the best
//! makespan. The name hash ([`Shard::owns`]) is the fallback for an object outside the
//! assignment.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// Shard `index` of `count` (0 ≤ index < count). Index 0-based, as Slurm's
/// `SLURM_ARRAY_TASK_ID` (with `--array=0-(N-1)`) and Kubernetes' `JOB_COMPLETION_INDEX`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// True when object `name` belongs to this shard: FNV-1a 64 of the name modulo `count`.
    /// Stable across runs, machines and releases, and independent of the input order.
    pub fn owns(&self, name: &str) -> bool {
        graspdb_store::hash::hash_bytes(name.as_bytes()) % u64::from(self.count)
            == u64::from(self.index)
    }
}

/// The cost estimate of one object: welded vertices × preshapes built.
pub fn object_cost(vertices: usize, preshapes: usize) -> u64 {
    (vertices as u64).saturating_mul(preshapes.max(1) as u64)
}

/// Welded vertex count of a mesh file, for [`object_cost`]; 0 when it cannot be loaded (the
/// owning shard then records the failure).
pub fn vertex_count(path: &Path) -> usize {
    graspdb_builder::mesh::io::load_mesh(path).map_or(0, |m| m.mesh.positions.len())
}

/// The shard of every object, from `(name, cost)` pairs, into `count` shards (see the module
/// docs). Depends only on the pairs as a set (not their order) and on `count`.
pub fn assign(objects: &[(String, u64)], count: u32) -> BTreeMap<String, u32> {
    let mut sorted: Vec<&(String, u64)> = objects.iter().collect();
    sorted.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    let mut load = vec![0u64; count.max(1) as usize];
    let mut out = BTreeMap::new();
    for (name, cost) in sorted {
        if out.contains_key(name) {
            continue;
        }
        let (best, _) = load
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.cmp(b.1).then(a.0.cmp(&b.0)))
            .unwrap_or((0, &0));
        if let Some(l) = load.get_mut(best) {
            *l = l.saturating_add(*cost);
        }
        out.insert(name.clone(), best as u32);
    }
    out
}

impl Shard {
    /// True when `assignment` (from [`assign`]) gives `name` to this shard; names outside it
    /// fall back to the name hash.
    pub fn owns_in(&self, assignment: &BTreeMap<String, u32>, name: &str) -> bool {
        match assignment.get(name) {
            Some(&i) => i == self.index,
            None => self.owns(name),
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard {s:?}: expected I/N, for example 0/4"))?;
        let index: u32 = i
            .trim()
            .parse()
            .map_err(|e| format!("shard index {i:?}: {e}"))?;
        let count: u32 = n
            .trim()
            .parse()
            .map_err(|e| format!("shard count {n:?}: {e}"))?;
        if count == 0 || index >= count {
            return Err(format!("shard {s:?}: need 0 <= I < N"));
        }
        Ok(Shard { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        assert_eq!("1/4".parse(), Ok(Shard { index: 1, count: 4 }));
        assert!("4/4".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
        assert!("x".parse::<Shard>().is_err());
    }

    /// Costs 9, 7, 6, 5, 4, 3 into 2 shards: LPT gives {9, 5, 3} = 17 and {7, 6, 4} = 17 (the
    /// name hash would put any split at all); the same assignment from any input order, and
    /// every object in exactly one shard.
    #[test]
    fn assignment_balances_cost_and_ignores_input_order() {
        let objects: Vec<(String, u64)> =
            [("a", 5), ("b", 9), ("c", 3), ("d", 7), ("e", 6), ("f", 4)]
                .iter()
                .map(|(n, c)| (n.to_string(), *c))
                .collect();
        let a = assign(&objects, 2);
        let mut rev = objects.clone();
        rev.reverse();
        assert_eq!(assign(&rev, 2), a);
        let total = |shard: u32| -> u64 {
            objects
                .iter()
                .filter(|(n, _)| a[n] == shard)
                .map(|(_, c)| c)
                .sum()
        };
        assert_eq!((total(0), total(1)), (17, 17));
        assert_eq!((a["a"], a["c"], a["e"], a["f"]), (0, 0, 1, 1));
        assert_eq!(a["b"], 0);
        assert_eq!(a["d"], 1);
        for n in 1..5 {
            let a = assign(&objects, n);
            for (name, _) in &objects {
                let owners = (0..n)
                    .filter(|&i| Shard { index: i, count: n }.owns_in(&a, name))
                    .count();
                assert_eq!(owners, 1, "{name} in {n} shards");
            }
        }
        // One heavy object alone in its shard, the light ones together.
        let skewed: Vec<(String, u64)> = vec![
            ("horse".into(), object_cost(48_485, 4)),
            ("mug".into(), object_cost(1_725, 4)),
            ("elephant".into(), object_cost(2_775, 4)),
        ];
        let a = assign(&skewed, 2);
        assert_ne!(a["horse"], a["mug"]);
        assert_eq!(a["mug"], a["elephant"]);
    }

    #[test]
    fn every_name_has_exactly_one_shard() {
        for n in 1..6 {
            for name in ["mug", "bottle", "box", "horse", "a", ""] {
                let owners = (0..n)
                    .filter(|&i| Shard { index: i, count: n }.owns(name))
                    .count();
                assert_eq!(owners, 1, "{name} in {n} shards");
            }
        }
    }
}
