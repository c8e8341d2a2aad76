//! The scaling and memory flags of every command that reads a mesh file (`build`, `plan`,
//! `match`, `inspect`, and `export`/`render --mesh`): one definition, flattened into each, and
//! one rule, [`graspdb_app::input::LoadOptions::from_flags`]. The commands of one object mesh
//! flatten [`MeshFile`], the mesh path with these flags.

use graspdb_app::input::{LoadOptions, Unit};
use graspdb_builder::budget::{MemoryBudget, DEFAULT_BYTES};
use std::path::PathBuf;

fn parse_unit(s: &str) -> Result<Unit, String> {
    s.parse()
}

/// `--longest-side M` and `--unit mm|cm|m|in`.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct MeshScale {
    /// Scale the mesh about the file origin so its longest bounding-box side is M metres
    /// (then --unit is ignored).
    #[arg(long, value_name = "M")]
    pub longest_side: Option<f64>,
    /// Unit of the mesh file's coordinates: mm, cm, m or in (default m). Objects longer than
    /// 5 m after scaling are refused with a hint at this flag.
    #[arg(long, value_name = "UNIT", value_parser = parse_unit)]
    pub unit: Option<Unit>,
    /// Memory budget per object (MiB): every allocation the input sizes (mesh parsing,
    /// surface points, fast marching and descriptors, wrench hulls, hand meshes) is estimated
    /// first, and an object over it fails alone, naming what was too big and the fix.
    #[arg(long, value_name = "MIB", default_value_t = DEFAULT_BYTES >> 20,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub max_memory_mib: u64,
}

impl MeshScale {
    /// The loader's options for these flags; a longest side that is not a positive length is
    /// refused here, naming the flag.
    pub fn load_options(&self) -> anyhow::Result<LoadOptions> {
        if let Some(l) = self.longest_side {
            anyhow::ensure!(
                l.is_finite() && l > 0.0,
                "--longest-side {l}: must be a positive length (m)"
            );
        }
        Ok(
            LoadOptions::from_flags(self.longest_side, self.unit.unwrap_or_default())
                .with_budget(self.budget()),
        )
    }

    /// The memory budget of `--max-memory-mib`.
    pub fn budget(&self) -> MemoryBudget {
        MemoryBudget::from_mib(self.max_memory_mib)
    }

    /// The unit, `m` when not given.
    pub fn unit(&self) -> Unit {
        self.unit.unwrap_or_default()
    }
}

/// `--mesh FILE` with its scaling flags: the one object mesh of `plan`, `match` and `inspect`.
#[derive(clap::Args, Debug, Clone)]
pub struct MeshFile {
    /// Object mesh file (OBJ, OFF, PLY or STL).
    #[arg(long)]
    pub mesh: PathBuf,
    #[command(flatten)]
    pub scale: MeshScale,
}
