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
}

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
            read_manifest(&p, out);
        } else if is_mesh(&p) {
            out.files.push(p);
        }
    }
}

fn read_manifest(path: &Path, out: &mut Inputs) {
    let parsed = std::fs::read_to_string(path)
        .map_err(|e| e.to_string())
        .and_then(|t| toml::from_str::<Manifest>(&t).map_err(|e| e.to_string()));
    match parsed {
        Ok(m) => {
            for (name, o) in m.objects {
                let bad = [("scale", o.scale), ("longest_side", o.longest_side)]
                    .into_iter()
                    .chain([("friction", o.friction)])
                    .find(|(_, v)| v.is_some_and(|v| !(v.is_finite() && v > 0.0)));
                if let Some((field, v)) = bad {
                    out.errors.push((
                        path.to_path_buf(),
                        format!("objects.{name}.{field} = {v:?}: must be a positive number"),
                    ));
                } else if o.scale.is_some() && o.longest_side.is_some() {
                    out.errors.push((
                        path.to_path_buf(),
                        format!("objects.{name}: give `scale` or `longest_side`, not both"),
                    ));
                } else {
                    out.options.insert(name, o);
                }
            }
        }
        Err(e) => out
            .errors
            .push((path.to_path_buf(), format!("bad manifest: {e}"))),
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
            read_manifest(p, &mut out);
        } else if p.exists() {
            out.files.push(p.clone());
        } else {
            out.errors
                .push((p.clone(), "no such file or directory".to_string()));
        }
    }
    out.files.sort();
    out.files.dedup();
    out
}
