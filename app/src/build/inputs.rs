//! Build inputs: mesh files and folders given to `--objects`, and `objects.toml` manifests.
//!
//! A folder contributes every file with a mesh extension (`obj`, `off`, `ply`, `stl`, any
//! case), recursively, in sorted path order, plus its `objects.toml` if present. A file given
//! explicitly is always an input (an unknown extension then fails with a reason). A manifest
//! (`objects.toml` in a folder, or any `.toml` file given to `--objects`) sets per-object
//! options, keyed by object name (the file stem):
//!
//! ```toml
//! [objects.mug]
//! scale = 0.001          # factor on the file's coordinates, or
//! longest_side = 0.25    # scale to this longest side (m)
//! friction = 0.8         # Coulomb μ for this object's grasps
//! ```
//!
//! A bad manifest is a failed input, and the objects it covers (the entry's object for a bad
//! value; every object of its folder, or of the build when given to `--objects`, when it does
//! not parse) are not built: built with the default options they would be wrong, so they stay
//! as stored. An entry whose name is no input's is reported with the close names.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Mesh file extensions the build reads (lower case).
pub const MESH_EXTENSIONS: [&str; 4] = ["obj", "off", "ply", "stl"];

/// Per-object options from a manifest.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectOptions {
    pub scale: Option<f64>,
    pub longest_side: Option<f64>,
    pub friction: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    #[serde(default)]
    objects: BTreeMap<String, ObjectOptions>,
}

/// The inputs found under the `--objects` paths.
#[derive(Debug, Default)]
pub struct Inputs {
    /// Mesh files, sorted, deduplicated.
    pub files: Vec<PathBuf>,
    /// Options by object name, merged over every manifest (later paths win).
    pub options: BTreeMap<String, ObjectOptions>,
    /// Paths that could not be read, and bad manifests: `(path, reason)`.
    pub errors: Vec<(PathBuf, String)>,
    /// What bad manifests cover: objects the build must leave as they are stored rather than
    /// build with default options the manifest meant to change (a mm mesh built as metres).
    held: Vec<Held>,
    /// The manifest each entry of `options` came from.
    sources: BTreeMap<String, PathBuf>,
}

/// Objects a bad manifest covers.
#[derive(Debug)]
enum Held {
    /// The object of a manifest entry with a bad value.
    Object(String),
    /// Every object below the folder of an unreadable `objects.toml`.
    Under(PathBuf),
    /// Every object: an unreadable manifest given to `--objects` applies to all of them.
    All,
}

impl Inputs {
    /// Whether `file` (object `name`) is covered by a bad manifest, so must not be built.
    pub fn held(&self, file: &Path, name: &str) -> bool {
        self.held.iter().any(|h| match h {
            Held::Object(n) => n == name,
            Held::Under(dir) => file.starts_with(dir),
            Held::All => true,
        })
    }
}

/// Said of the objects a bad manifest covers: they are left as stored.
const HELD: &str = "not built until the manifest is fixed; stored records are kept";

fn is_mesh(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| MESH_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

pub use crate::input::object_name;

fn walk(dir: &Path, out: &mut Inputs) {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) => {
            out.errors.push((dir.to_path_buf(), e.to_string()));
            return;
        }
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        if p.is_dir() {
            walk(&p, out);
        } else if p.file_name().is_some_and(|n| n == "objects.toml") {
            read_manifest(&p, out, Held::Under(dir.to_path_buf()));
        } else if is_mesh(&p) {
            out.files.push(p);
        }
    }
}

/// Reads the manifest at `path`; `covers` is what it applies to if it cannot be read.
fn read_manifest(path: &Path, out: &mut Inputs, covers: Held) {
    let parsed = std::fs::read_to_string(path)
        .map_err(|e| e.to_string())
        .and_then(|t| {
            toml::from_str::<Manifest>(&t).map_err(|e| graspdb_schema::toml_error::one_line(&t, &e))
        });
    match parsed {
        Ok(m) => {
            for (name, o) in m.objects {
                let bad = [("scale", o.scale), ("longest_side", o.longest_side)]
                    .into_iter()
                    .chain([("friction", o.friction)])
                    .find(|(_, v)| v.is_some_and(|v| !(v.is_finite() && v > 0.0)));
                if let Some((field, Some(v))) = bad {
                    out.errors.push((
                        path.to_path_buf(),
                        format!(
                            "objects.{name}.{field} = {v}: must be a positive number ({name} {HELD})"
                        ),
                    ));
                    out.held.push(Held::Object(name));
                } else if o.scale.is_some() && o.longest_side.is_some() {
                    out.errors.push((
                        path.to_path_buf(),
                        format!(
                            "objects.{name}: give `scale` or `longest_side`, not both ({name} {HELD})"
                        ),
                    ));
                    out.held.push(Held::Object(name));
                } else {
                    out.sources.insert(name.clone(), path.to_path_buf());
                    out.options.insert(name, o);
                }
            }
        }
        Err(e) => {
            let what = match &covers {
                Held::All => "every object",
                _ => "the objects in its folder",
            };
            out.errors.push((
                path.to_path_buf(),
                format!("bad manifest ({what}: {HELD}): {e}"),
            ));
            out.held.push(covers);
        }
    }
}

/// Collects the inputs of `paths` (files and folders).
pub fn collect(paths: &[PathBuf]) -> Inputs {
    let mut out = Inputs::default();
    for p in paths {
        if p.is_dir() {
            walk(p, &mut out);
        } else if p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
        {
            read_manifest(p, &mut out, Held::All);
        } else if p.exists() {
            out.files.push(p.clone());
        } else {
            out.errors
                .push((p.clone(), "no such file or directory".to_string()));
        }
    }
    out.files.sort();
    out.files.dedup();
    // A manifest entry for no input is most likely a misspelt name, whose object is then built
    // without the options meant for it.
    let names: Vec<String> = out.files.iter().map(|f| object_name(f)).collect();
    let unknown: Vec<String> = out
        .options
        .keys()
        .filter(|k| !names.contains(k))
        .cloned()
        .collect();
    for name in unknown {
        out.options.remove(&name);
        let hint = if names.is_empty() {
            "there are no mesh inputs".to_string()
        } else {
            crate::lookup::close_names(&name, &names)
        };
        let source = out.sources.remove(&name).unwrap_or_default();
        out.errors.push((
            source,
            format!("objects.{name}: no input object has this name ({hint})"),
        ));
    }
    out
}
