//! The per-object memory budget: every allocation whose size the input drives (mesh parsing
//! and clean-up, object surface points, geodesic descriptors, the 6-D wrench hull, the hand's
//! distance grid and mesh) is estimated *before* it is made and checked against one
//! [`MemoryBudget`]; an estimate over the limit is a typed [`BudgetError`] that says what was
//! too big, the estimate, the limit and the fix, never an allocation failure that aborts the
//! process (and with it a whole batch).
//!
//! Estimates are deliberately upper-side: each counts the elements the site will make from
//! the input (points, vertices, faces, facets) times the bytes each one costs in the site's
//! own data structures (`size_of` where the type is ours, a documented per-element figure for
//! hash maps and qhull). They bound one site at a time; the budget is not a global allocator.

use std::fmt;

/// The default budget per object: 2 GiB, the peak RSS the batch promises for one object.
pub const DEFAULT_BYTES: u64 = 2 << 30;

/// A byte limit for the allocations of one object (or one hand preshape, or one `quality`
/// call). `Default` is [`DEFAULT_BYTES`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryBudget {
    limit: u64,
}

impl Default for MemoryBudget {
    fn default() -> MemoryBudget {
        MemoryBudget {
            limit: DEFAULT_BYTES,
        }
    }
}

/// Where the input drives an allocation; each site knows its fix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Site {
    /// Parsing a mesh file (counts from its header).
    MeshFile,
    /// Welding and orienting a parsed mesh (`mesh::cleanup`).
    MeshCleanup,
    /// The object's surface points for contacts and penetration (`collision::object`).
    SurfacePoints,
    /// Fast marching and geodesic circles of the sampled vertices (`descriptor::patch`).
    Geodesic,
    /// The 6-D convex hull of the primitive contact wrenches (`stability::ferrari_canny`).
    Hull,
    /// The hand's signed distance grid and its marching-tetrahedra mesh (`hand`).
    HandMesh,
    /// The palm neighbourhood poses of the final configuration (`adjustment::palm`), one set
    /// per candidate in flight.
    PalmSamples,
    /// A rendered picture's colour, depth and x-ray buffers (`scene::raster`).
    Picture,
}

impl Site {
    /// What the site allocates, for messages.
    pub fn what(self) -> &'static str {
        match self {
            Site::MeshFile => "parsing the mesh file",
            Site::MeshCleanup => "cleaning up the mesh (weld, orient)",
            Site::SurfacePoints => "the object's surface points",
            Site::Geodesic => "the geodesic descriptors (fast marching)",
            Site::Hull => "the 6-D wrench hull",
            Site::HandMesh => "the hand mesh",
            Site::PalmSamples => "the palm neighbourhood samples",
            Site::Picture => "the picture",
        }
    }

    /// How to bring the input under the budget.
    pub fn fix(self) -> &'static str {
        match self {
            Site::MeshFile | Site::MeshCleanup => {
                "simplify the mesh (fewer vertices and faces), or raise --max-memory-mib"
            }
            Site::SurfacePoints => {
                "the object is very large for a hand: if the file is not in metres pass \
                 --unit mm|cm|in, or scale it with --longest-side METRES (or raise \
                 --max-memory-mib)"
            }
            Site::Geodesic => {
                "give fewer --samples, a coarser mesh, or a smaller object (--longest-side \
                 METRES, --unit mm|cm|m|in), or raise --max-memory-mib"
            }
            Site::Hull => {
                "use fewer contacts (--contacts-per-link, or fewer in the --contacts file) or \
                 fewer friction cone edges (--edges, --cone-edges)"
            }
            Site::HandMesh => {
                "use a coarser hand_mesh.grid_spacing, or a smaller hand, or raise \
                 --max-memory-mib"
            }
            Site::PalmSamples => "give fewer --palm-samples",
            Site::Picture => "give a smaller --size",
        }
    }
}

impl fmt::Display for Site {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.what())
    }
}

/// An allocation that would exceed the budget; nothing of its size was allocated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "over the memory budget: {site} ({detail}) would take about {}, more than the per-object \
     limit of {}; {}",
    mib(*estimate),
    mib(*limit),
    site.fix()
)]
pub struct BudgetError {
    pub site: Site,
    /// The counts the estimate came from, e.g. "3.1e9 points at spacing 0.002 m".
    pub detail: String,
    /// Estimated bytes.
    pub estimate: u64,
    /// The budget's limit (bytes).
    pub limit: u64,
}

/// Bytes as MiB (or GiB above 10 GiB) for messages.
fn mib(bytes: u64) -> String {
    let m = bytes as f64 / (1u64 << 20) as f64;
    if m >= 10240.0 {
        format!("{:.1} GiB", m / 1024.0)
    } else {
        format!("{m:.0} MiB")
    }
}

impl MemoryBudget {
    /// A budget of `bytes`.
    pub const fn new(bytes: u64) -> MemoryBudget {
        MemoryBudget { limit: bytes }
    }

    /// A budget of `mib` MiB (the CLI's `--max-memory-mib`).
    pub const fn from_mib(mib: u64) -> MemoryBudget {
        MemoryBudget {
            limit: mib.saturating_mul(1 << 20),
        }
    }

    /// The limit in bytes.
    pub const fn limit(&self) -> u64 {
        self.limit
    }

    /// `Ok` when `estimate` bytes fit; else the error for `site`, with `detail` (called only
    /// on failure) naming the counts. The estimate is a byte count, or an `f64` computed from
    /// lengths ([`Estimate`]).
    pub fn check(
        &self,
        site: Site,
        estimate: impl Estimate,
        detail: impl FnOnce() -> String,
    ) -> Result<(), BudgetError> {
        let estimate = estimate.bytes();
        if estimate <= self.limit {
            Ok(())
        } else {
            Err(BudgetError {
                site,
                detail: detail(),
                estimate,
                limit: self.limit,
            })
        }
    }
}

/// A byte estimate a [`MemoryBudget`] can check.
pub trait Estimate {
    /// The estimate in bytes.
    fn bytes(self) -> u64;
}

impl Estimate for u64 {
    fn bytes(self) -> u64 {
        self
    }
}

/// A count computed in `f64` from lengths can overflow any integer, or be NaN for a broken
/// input: non-finite or huge is over any budget.
impl Estimate for f64 {
    fn bytes(self) -> u64 {
        if self.is_finite() && self >= 0.0 {
            // `as` saturates at u64::MAX.
            self.ceil() as u64
        } else {
            u64::MAX
        }
    }
}

/// `n · per` bytes, saturating.
pub fn bytes(n: usize, per: usize) -> u64 {
    (n as u64).saturating_mul(per as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_two_gib_and_from_mib_matches() {
        assert_eq!(MemoryBudget::default().limit(), 2 * 1024 * 1024 * 1024);
        assert_eq!(MemoryBudget::from_mib(2048), MemoryBudget::default());
        assert_eq!(MemoryBudget::from_mib(u64::MAX).limit(), u64::MAX);
    }

    #[test]
    fn over_budget_names_site_estimate_limit_and_fix() {
        let b = MemoryBudget::from_mib(100);
        assert!(b.check(Site::Hull, 100 << 20, || unreachable!()).is_ok());
        let e = b
            .check(Site::SurfacePoints, 3 << 30, || "1e9 points".into())
            .unwrap_err();
        let s = e.to_string();
        for part in [
            "surface points",
            "1e9 points",
            "3072 MiB",
            "100 MiB",
            "--unit mm",
            "--longest-side",
        ] {
            assert!(s.contains(part), "{part:?} in {s}");
        }
        for bad in [f64::NAN, f64::INFINITY, -1.0, 1e300] {
            assert!(b.check(Site::Geodesic, bad, String::new).is_err());
        }
    }
}
