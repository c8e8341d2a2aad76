//! The selection flags that `export` and `render` share, and their translation into
//! [`graspdb_app::show::ShowRequest`] (the selection itself lives in `graspdb_app::show`).

use graspdb_app::show::{Pick, ShowRequest, Source};
use std::path::PathBuf;

/// What to show: an object from a store (with its grasps, or its placements when it has no
/// grasps) or a mesh file, and which grasps.
#[derive(clap::Args, Debug, Clone)]
pub struct Selection {
    /// Grasp store to read the object, its mesh and its grasps from.
    #[arg(long, requires = "object", conflicts_with = "mesh")]
    pub store: Option<PathBuf>,
    /// Object name in the store (the mesh file's stem); an unknown name lists the close ones.
    #[arg(long, requires = "store")]
    pub object: Option<String>,
    /// A mesh file (OBJ, OFF, PLY, STL) to show instead of a store object.
    #[arg(long, required_unless_present = "store")]
    pub mesh: Option<PathBuf>,
    /// With --mesh: --longest-side M, --unit mm|cm|m|in.
    #[command(flatten)]
    pub scale: crate::mesh_args::MeshScale,
    /// With --store: a stored hand's name, or a hand file whose hand is stored (default: the
    /// store's first hand by name, as `query`). With --mesh: a hand file, a built-in hand
    /// (sah) or NAME for data/hands/NAME.toml (default: sah).
    #[arg(long, value_name = "FILE|NAME")]
    pub hand: Option<String>,
    /// Only grasps or placements of this preshape. With --mesh the pipeline runs for this
    /// preshape only; the default there is `paper_closed` (the hand's first preshape if it has
    /// none), or every preshape of the hand when -k/--top is given.
    #[arg(long)]
    pub preshape: Option<String>,
    /// Show the grasp of this rank (0 = best; the rank order of `graspdb query`: stable
    /// first, then ε descending, then Ds ascending). Default 0.
    #[arg(long, conflicts_with = "top")]
    pub rank: Option<usize>,
    /// Show the N best grasps (render: a grid of N tiles).
    // At least 1: `-k 0` used to show one grasp anyway.
    #[arg(
        short = 'k',
        long = "top",
        value_name = "N",
        value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..)
    )]
    pub top: Option<usize>,
    /// Show the matching placements, by Ds ascending, instead of the final grasps: the hand in
    /// its preshape at the matched pose, no final configuration, no contacts, no ε (the paper's
    /// Fig. 6). With --mesh only matching runs, not the final configuration.
    #[arg(long)]
    pub placements: bool,
    /// With --mesh: how many object vertices to sample and describe (default 1000, the
    /// paper's m). Fewer is quicker and finds fewer placements.
    #[arg(long, requires = "mesh")]
    pub samples: Option<u32>,
    /// With --mesh: show the mesh alone, without running the pipeline.
    #[arg(
        long,
        requires = "mesh",
        conflicts_with_all = ["hand", "preshape", "rank", "top", "placements", "samples"]
    )]
    pub mesh_only: bool,
}

impl Selection {
    /// The request for `graspdb_app::show::select`.
    pub fn request(&self) -> anyhow::Result<ShowRequest> {
        let source = match (&self.store, &self.object, &self.mesh) {
            (Some(dir), Some(object), None) => Source::Store {
                dir: dir.clone(),
                object: object.clone(),
            },
            (None, _, Some(path)) => Source::Mesh {
                path: path.clone(),
                load: self.scale.load_options()?,
            },
            _ => anyhow::bail!("give either --store DIR --object NAME, or --mesh FILE"),
        };
        Ok(ShowRequest {
            source,
            hand: self.hand.clone(),
            preshape: self.preshape.clone(),
            pick: match (self.rank, self.top) {
                (_, Some(n)) => Pick::Best(n),
                (r, None) => Pick::Rank(r.unwrap_or(0)),
            },
            placements: self.placements,
            samples: self.samples,
            mesh_only: self.mesh_only,
        })
    }

    /// Resolves the selection, printing its notes on stderr.
    pub fn select(&self) -> anyhow::Result<graspdb_app::show::Selected> {
        let selected = graspdb_app::show::select(&self.request()?)?;
        for n in &selected.notes {
            eprintln!("{n}");
        }
        Ok(selected)
    }
}
