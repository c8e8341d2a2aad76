//! `--shard I/N`: a stable partition of objects by the hash of their name.

use std::fmt;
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
