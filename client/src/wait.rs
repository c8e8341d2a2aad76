//! How a peer of a query endpoint waits for the other side; server and client take the same
//! modes (see `docs/design/query.md`).

/// How a peer waits for the other side.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WaitMode {
    /// Busy-poll.
    #[default]
    Spin,
    /// Sleep on an iceoryx2 event until woken.
    Block,
    /// Spin for a while, then block.
    Hybrid,
}

impl std::str::FromStr for WaitMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "spin" => Ok(WaitMode::Spin),
            "block" => Ok(WaitMode::Block),
            "hybrid" => Ok(WaitMode::Hybrid),
            _ => Err(format!("unknown wait mode `{s}` (spin, block or hybrid)")),
        }
    }
}

impl std::fmt::Display for WaitMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            WaitMode::Spin => "spin",
            WaitMode::Block => "block",
            WaitMode::Hybrid => "hybrid",
        })
    }
}

// Spin, then yield: how a busy-polling peer waits without starving the others.
// A thread that only spins keeps its core for a whole scheduler time slice (several ms) when
// more threads spin than there are cores, which is where spinning's p99.9 of 12 ms with four
// clients on two cores came from. Spinning for a few microseconds first keeps the fast path
// free of syscalls; yielding afterwards hands the core to a peer that has work (a
// `sched_yield` returns at once when nobody else is runnable).

/// Polls spun before each further poll yields the core (≈ 5–15 µs of polling).
pub const SPINS_BEFORE_YIELD: u32 = 128;

/// The wait state of one polling loop; [`Backoff::reset`] it when work arrives.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Backoff {
    spins: u32,
}

impl Backoff {
    /// Waits a little before the next poll: a CPU spin hint at first, then a yield.
    pub fn snooze(&mut self) {
        if self.spins < SPINS_BEFORE_YIELD {
            self.spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }

    /// Work arrived: spin again before yielding.
    pub fn reset(&mut self) {
        self.spins = 0;
    }

    /// Whether the next [`Backoff::snooze`] yields.
    pub fn yielding(&self) -> bool {
        self.spins >= SPINS_BEFORE_YIELD
    }
}

#[cfg(test)]
mod backoff_tests {
    use super::*;

    #[test]
    fn spins_then_yields_until_reset() {
        let mut b = Backoff::default();
        for _ in 0..SPINS_BEFORE_YIELD {
            assert!(!b.yielding());
            b.snooze();
        }
        assert!(b.yielding());
        b.snooze();
        assert!(b.yielding());
        b.reset();
        assert!(!b.yielding());
    }
}
