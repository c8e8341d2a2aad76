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
