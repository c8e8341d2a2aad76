//! The store's identity: a random UUID (version 4) made when a store's first generation is
//! written, carried by `CURRENT` and by every generation file. A server compares it with the
//! one it serves, so a store that was deleted and built again (which restarts at
//! generation 1) is recognised as new, and another store on the same service is refused.

use std::fmt;
use std::io::Read;

/// A store UUID (16 bytes).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StoreId(pub [u8; 16]);

impl StoreId {
    /// A fresh random id, from the kernel's random source (`/dev/urandom`); where that cannot be
    /// read, from the clock, the process id and a stack address, hashed.
    pub fn new_random() -> StoreId {
        let mut b = [0u8; 16];
        let ok = std::fs::File::open("/dev/urandom")
            .and_then(|mut f| f.read_exact(&mut b))
            .is_ok();
        if !ok {
            let t = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos());
            let local = 0u8;
            let a = crate::hash::hash_bytes(&t.to_le_bytes());
            let c = crate::hash::hash_bytes(
                &[
                    u64::from(std::process::id()).to_le_bytes(),
                    (&local as *const u8 as usize as u64).to_le_bytes(),
                ]
                .concat(),
            );
            b[..8].copy_from_slice(&a.to_le_bytes());
            b[8..].copy_from_slice(&c.to_le_bytes());
        }
        b[6] = (b[6] & 0x0f) | 0x40;
        b[8] = (b[8] & 0x3f) | 0x80;
        StoreId(b)
    }

    /// Parses the hyphenated form `xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx`.
    pub fn parse(s: &str) -> Option<StoreId> {
        let hex: String = s.chars().filter(|&c| c != '-').collect();
        if hex.len() != 32 || s.len() != 36 {
            return None;
        }
        let mut b = [0u8; 16];
        for (i, byte) in b.iter_mut().enumerate() {
            *byte = u8::from_str_radix(hex.get(2 * i..2 * i + 2)?, 16).ok()?;
        }
        Some(StoreId(b))
    }
}

impl fmt::Display for StoreId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, b) in self.0.iter().enumerate() {
            if matches!(i, 4 | 6 | 8 | 10) {
                f.write_str("-")?;
            }
            write!(f, "{b:02x}")?;
        }
        Ok(())
    }
}

impl fmt::Debug for StoreId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "StoreId({self})")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn store_id_round_trips_and_differs() {
        let a = StoreId::new_random();
        let b = StoreId::new_random();
        assert_ne!(a, b);
        assert_eq!(StoreId::parse(&a.to_string()), Some(a));
        assert_eq!(a.to_string().len(), 36);
        assert_eq!(StoreId::parse("not-a-uuid"), None);
    }
}
