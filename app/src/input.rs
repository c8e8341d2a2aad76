//! The one input loader: object meshes ([`load_object`]) and hands ([`load_hand`]).
//!
//! Every command that reads a mesh file or a hand goes through here, so a mesh is parsed,
//! cleaned, scaled and validated one way, and every error has one wording that starts with
//! the file concerned.
//!
//! A hand *spec* (the value of `--hand`) is, in this order: an existing file (a hand TOML),
//! a built-in hand name ([`BUILTIN_HANDS`]: `sah`, the repository's `data/hands/sah.toml`
//! compiled into the binary), or `NAME` for `data/hands/NAME.toml` under the working
//! directory. Commands that read a store also accept a stored hand's name
//! ([`crate::lookup::stored_hand`]).

use graspdb_builder::budget::MemoryBudget;
use graspdb_builder::mesh::io::{
    format_of, load_mesh_bytes_within, load_mesh_within, LoadedMesh, MeshError,
};
use graspdb_builder::mesh::scale::scale_to_longest_side;
use graspdb_builder::mesh::SurfaceMesh;
use graspdb_schema::HandModel;
use std::path::{Path, PathBuf};

/// How an object's file coordinates are scaled into the object frame (design.md: object frame
/// = file coordinates × the recorded scale, no recentring).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum ScaleSpec {
    /// Multiply by this factor (1.0: as given).
    Factor(f64),
    /// Scale uniformly about the file origin so the bounding box's longest side is this (m).
    LongestSide(f64),
}

impl ScaleSpec {
    /// The file's own coordinates.
    pub const AS_GIVEN: ScaleSpec = ScaleSpec::Factor(1.0);

    /// `--longest-side M` when given, else as given.
    pub fn longest_side_or_as_given(longest_side: Option<f64>) -> ScaleSpec {
        longest_side.map_or(ScaleSpec::AS_GIVEN, ScaleSpec::LongestSide)
    }
}

/// A length unit of mesh file coordinates (`--unit mm|cm|m|in`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Unit {
    Mm,
    Cm,
    #[default]
    M,
    In,
}

impl Unit {
    /// Every unit, in the order `--help` lists them.
    pub const ALL: [Unit; 4] = [Unit::Mm, Unit::Cm, Unit::M, Unit::In];

    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Unit::Mm => 0.001,
            Unit::Cm => 0.01,
            Unit::M => 1.0,
            Unit::In => 0.0254,
        }
    }

    /// The flag value: `mm`, `cm`, `m`, `in`.
    pub fn name(self) -> &'static str {
        match self {
            Unit::Mm => "mm",
            Unit::Cm => "cm",
            Unit::M => "m",
            Unit::In => "in",
        }
    }
}

impl std::str::FromStr for Unit {
    type Err = String;
    fn from_str(s: &str) -> Result<Unit, String> {
        Unit::ALL
            .into_iter()
            .find(|u| u.name() == s)
            .ok_or_else(|| format!("unknown unit {s:?} (units: mm, cm, m, in)"))
    }
}

/// Longest side (m) of an object any command accepts; a larger one is refused, before any
/// allocation that grows with its size, with a hint at `--unit` or `--longest-side`: an object
/// far larger than a hand is almost always a file in another unit (a 100 mm cube read as
/// metres once asked for 3 GiB of surface samples).
pub const MAX_OBJECT_SIDE: f64 = 5.0;

/// How to load an object mesh. This is the one place for options that every mesh-reading
/// command shares (`--longest-side`, `--unit`, the size limit, `--max-memory-mib`), so that
/// every command gets them alike: [`LoadOptions::from_flags`] is the one rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadOptions {
    pub scale: ScaleSpec,
    /// The unit the file was declared in (for messages: the hint does not suggest the unit
    /// already given).
    pub unit: Unit,
    /// Objects longer than this after scaling are refused (m).
    pub max_side: f64,
    /// The per-object memory budget: the mesh's parse and clean-up here, and every later
    /// input-driven allocation of the commands that load it (`--max-memory-mib`).
    pub budget: MemoryBudget,
}

impl Default for LoadOptions {
    fn default() -> LoadOptions {
        LoadOptions {
            scale: ScaleSpec::AS_GIVEN,
            unit: Unit::M,
            max_side: MAX_OBJECT_SIDE,
            budget: MemoryBudget::default(),
        }
    }
}

impl From<ScaleSpec> for LoadOptions {
    fn from(scale: ScaleSpec) -> LoadOptions {
        LoadOptions {
            scale,
            ..LoadOptions::default()
        }
    }
}

impl LoadOptions {
    /// The one rule of `--longest-side M` and `--unit U`: a longest side scales the mesh to
    /// that size (the unit then does not matter, so it is ignored); else the file's coordinates
    /// are multiplied by the unit's metres (`--unit mm`: × 0.001).
    pub fn from_flags(longest_side: Option<f64>, unit: Unit) -> LoadOptions {
        LoadOptions {
            scale: match longest_side {
                Some(l) => ScaleSpec::LongestSide(l),
                None => ScaleSpec::Factor(unit.metres()),
            },
            unit,
            max_side: MAX_OBJECT_SIDE,
            budget: MemoryBudget::default(),
        }
    }

    /// These options with `budget`.
    pub fn with_budget(self, budget: MemoryBudget) -> LoadOptions {
        LoadOptions { budget, ..self }
    }
}

/// A loaded, cleaned and scaled object mesh.
#[derive(Debug, Clone)]
pub struct PreparedObject {
    /// Welded, oriented mesh in the object frame.
    pub mesh: SurfaceMesh,
    /// Factor applied to the file's coordinates.
    pub object_scale: f64,
    /// No boundary edges.
    pub closed: bool,
    /// Clean-up warnings (components, boundary edges, ...).
    pub warnings: Vec<String>,
}

/// A loaded object with its name (the file stem, as in a store).
#[derive(Debug, Clone)]
pub struct LoadedObject {
    pub name: String,
    pub prepared: PreparedObject,
}

/// Why an input could not be used. Every message starts with the file (or hand spec)
/// concerned.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("{file}: cannot scale: {reason}")]
    Scale { file: String, reason: String },
    #[error("{file}: cannot read the hand file: {reason}")]
    HandFile { file: String, reason: String },
    #[error("{0}")]
    Hand(#[from] graspdb_schema::hand::HandModelError),
    #[error("--hand {spec:?}: neither a hand file nor a known hand (hands: {known})")]
    UnknownHand { spec: String, known: String },
    #[error(
        "{file}: the object is {longest:.4e} m long after scaling, far larger than a hand (at \
         most {max} m): {hint}"
    )]
    TooLarge {
        file: String,
        longest: f64,
        max: f64,
        hint: String,
    },
}

/// What to suggest for an object over the size limit, given how it was loaded.
fn size_hint(opts: &LoadOptions) -> String {
    match (opts.scale, opts.unit) {
        (ScaleSpec::LongestSide(_), _) => "give a smaller --longest-side METRES".to_string(),
        (_, Unit::M) => "if the file is in millimetres, pass --unit mm (or --unit cm, --unit in), \
                         or scale it with --longest-side METRES"
            .to_string(),
        (_, u) => format!(
            "read with --unit {}; if the file is in another unit, pass that --unit (mm, cm, m, \
             in), or scale it with --longest-side METRES",
            u.name()
        ),
    }
}

/// The object name of a mesh file: its stem.
pub fn object_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads, parses, cleans and scales a mesh file (OBJ, OFF, PLY, STL).
pub fn load_object(path: &Path, opts: &LoadOptions) -> Result<LoadedObject, InputError> {
    check_scale(path, opts.scale)?;
    let loaded = load_mesh_within(path, &opts.budget)?;
    Ok(LoadedObject {
        name: object_name(path),
        prepared: prepare(path, loaded, opts)?,
    })
}

/// [`load_object`] of bytes already read (the build driver hashes them first). `path` is for
/// messages and the format (by extension).
pub fn load_object_bytes(
    path: &Path,
    bytes: &[u8],
    opts: &LoadOptions,
) -> Result<PreparedObject, InputError> {
    check_scale(path, opts.scale)?;
    let loaded = load_mesh_bytes_within(
        bytes,
        format_of(path)?,
        &path.display().to_string(),
        &opts.budget,
    )?;
    prepare(path, loaded, opts)
}

fn bad_scale(path: &Path, reason: String) -> InputError {
    InputError::Scale {
        file: path.display().to_string(),
        reason,
    }
}

fn check_scale(path: &Path, scale: ScaleSpec) -> Result<(), InputError> {
    match scale {
        ScaleSpec::Factor(f) if !(f.is_finite() && f > 0.0) => Err(bad_scale(
            path,
            format!("factor {f}: must be a positive number"),
        )),
        ScaleSpec::LongestSide(l) if !(l.is_finite() && l > 0.0) => Err(bad_scale(
            path,
            format!("longest side {l}: must be a positive length in metres"),
        )),
        _ => Ok(()),
    }
}

/// Scales a loaded mesh into the object frame.
fn prepare(
    path: &Path,
    loaded: LoadedMesh,
    opts: &LoadOptions,
) -> Result<PreparedObject, InputError> {
    let mut mesh = loaded.mesh;
    let object_scale = match opts.scale {
        ScaleSpec::Factor(f) => {
            if f != 1.0 {
                mesh.map_positions(|p| p * f);
            }
            f
        }
        ScaleSpec::LongestSide(l) => scale_to_longest_side(&mut mesh, l),
    };
    if !(object_scale.is_finite() && object_scale > 0.0) {
        return Err(bad_scale(path, format!("factor {object_scale}")));
    }
    // Before anything sized by the object (surface samples, descriptors, FMM) is allocated.
    let longest = mesh.bounding_box().map_or(0.0, |(lo, hi)| (hi - lo).max());
    if !(longest.is_finite() && longest <= opts.max_side) {
        return Err(InputError::TooLarge {
            file: path.display().to_string(),
            longest,
            max: opts.max_side,
            hint: size_hint(opts),
        });
    }
    Ok(PreparedObject {
        mesh,
        object_scale,
        closed: loaded.report.closed,
        warnings: loaded.report.warnings,
    })
}

/// The SAH hand file (`data/hands/sah.toml`), embedded so the default hand works from any
/// directory.
pub const SAH_HAND_TOML: &str = include_str!("../../data/hands/sah.toml");

/// Origin shown in messages about the embedded SAH hand.
pub const SAH_HAND_ORIGIN: &str = "<built-in data/hands/sah.toml>";

/// Hands built into the binary: `(name, origin for messages, TOML)`.
pub const BUILTIN_HANDS: &[(&str, &str, &str)] = &[("sah", SAH_HAND_ORIGIN, SAH_HAND_TOML)];

/// The default hand of every command: the built-in SAH.
pub const DEFAULT_HAND: &str = "sah";

/// Where `NAME` hand specs are looked up, relative to the working directory.
pub const HAND_DIR: &str = "data/hands";

/// A hand and where it came from (a file, or a built-in origin), for messages.
#[derive(Debug, Clone)]
pub struct LoadedHand {
    pub model: HandModel,
    pub origin: String,
}

/// Parses and validates hand TOML; `origin` prefixes every error.
pub fn parse_hand(text: &str, origin: &str) -> Result<HandModel, InputError> {
    Ok(HandModel::from_toml_str(text, origin)?)
}

/// The hand of a spec (module doc): a file, a built-in name, or `data/hands/NAME.toml`. An
/// unknown name is refused with the names that would work.
pub fn load_hand(spec: &str) -> Result<LoadedHand, InputError> {
    let (origin, text) = hand_text(spec, &[])?;
    Ok(LoadedHand {
        model: parse_hand(&text, &origin)?,
        origin,
    })
}

/// The text of a hand spec's TOML and its origin for messages, without parsing it (the build
/// driver parses through its stages). `also_known` are more names to list when the spec names
/// nothing (a store's hands).
pub fn hand_text(spec: &str, also_known: &[&str]) -> Result<(String, String), InputError> {
    let read = |path: &Path| {
        let origin = path.display().to_string();
        std::fs::read_to_string(path)
            .map(|text| (origin.clone(), text))
            .map_err(|e| InputError::HandFile {
                file: origin,
                reason: e.to_string(),
            })
    };
    let path = Path::new(spec);
    // A robot description is not a hand file; parsed as TOML it gave "key with no value,
    // expected `=`" at the first `<`.
    let description = path
        .extension()
        .and_then(|e| e.to_str())
        .filter(|e| ["urdf", "xml", "mjcf"].contains(&e.to_ascii_lowercase().as_str()));
    if let (Some(ext), true) = (description, path.is_file()) {
        let flag = if ext.eq_ignore_ascii_case("urdf") {
            "urdf"
        } else {
            "mjcf"
        };
        return Err(InputError::HandFile {
            file: path.display().to_string(),
            reason: format!(
                "a robot description, not a hand file (TOML): make one with `graspdb hand-import --{flag} {spec} --out HAND.toml`"
            ),
        });
    }
    if path.is_file() {
        return read(path);
    }
    if let Some(p) = hand_dir_file(spec).filter(|p| p.is_file()) {
        return read(&p);
    }
    if let Some((_, origin, text)) = BUILTIN_HANDS.iter().find(|(n, _, _)| *n == spec) {
        return Ok((origin.to_string(), text.to_string()));
    }
    Err(InputError::UnknownHand {
        spec: spec.to_string(),
        known: known_hand_names(also_known).join(", "),
    })
}

/// `data/hands/NAME.toml` for a plain name (no path separators, no extension).
fn hand_dir_file(spec: &str) -> Option<PathBuf> {
    let plain =
        !spec.is_empty() && !spec.contains(['/', '\\']) && Path::new(spec).extension().is_none();
    plain.then(|| Path::new(HAND_DIR).join(format!("{spec}.toml")))
}

/// The hand names a spec may give: `extra` (a store's hands), the built-in hands and the
/// files in `data/hands/`, sorted, without repeats.
pub fn known_hand_names(extra: &[&str]) -> Vec<String> {
    let mut names: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    names.extend(BUILTIN_HANDS.iter().map(|(n, _, _)| n.to_string()));
    if let Ok(dir) = std::fs::read_dir(HAND_DIR) {
        for e in dir.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "toml") {
                names.push(object_name(&p));
            }
        }
    }
    names.sort();
    names.dedup();
    names
}

/// The names of a hand's preshapes, comma-separated, for error messages.
pub fn preshape_names(hand: &HandModel) -> String {
    hand.preshapes
        .iter()
        .map(|p| p.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Errors that refuse a name say which names would work.
#[derive(Debug, thiserror::Error)]
#[error("hand {hand:?} has no preshape {preshape:?} (preshapes: {known})")]
pub struct UnknownPreshape {
    pub hand: String,
    pub preshape: String,
    pub known: String,
}

/// Checks that `hand` has `preshape`; the error lists the preshapes it has.
pub fn check_preshape(hand: &HandModel, preshape: &str) -> Result<(), UnknownPreshape> {
    if hand.preshapes.iter().any(|p| p.name == preshape) {
        Ok(())
    } else {
        Err(UnknownPreshape {
            hand: hand.name.clone(),
            preshape: preshape.to_string(),
            known: preshape_names(hand),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_sah_loads_and_unknown_hand_lists_the_known_ones() {
        let sah = load_hand("sah").unwrap();
        assert_eq!(sah.model.name, "sah");
        let e = load_hand("no_such_hand_xyz").unwrap_err().to_string();
        assert!(e.contains("no_such_hand_xyz") && e.contains("sah"), "{e}");
    }

    #[test]
    fn unknown_preshape_lists_the_preshapes() {
        let sah = load_hand("sah").unwrap().model;
        let e = check_preshape(&sah, "fist_xyz").unwrap_err().to_string();
        assert!(e.contains("fist_xyz"), "{e}");
        for p in &sah.preshapes {
            assert!(e.contains(&p.name), "{e}");
        }
    }

    #[test]
    fn bad_scale_names_the_file() {
        let e = load_object_bytes(
            Path::new("x.off"),
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
            &ScaleSpec::LongestSide(-1.0).into(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("x.off: "), "{e}");
    }

    #[test]
    fn missing_file_names_the_file() {
        let e = load_object(Path::new("/no/such/mesh.obj"), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("/no/such/mesh.obj: "), "{e}");
    }
}
