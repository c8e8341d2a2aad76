//! The workspace's dependency rule, read from `cargo metadata`: which crate may link what.
//!
//! Normal and build dependencies count (what a binary that depends on the crate links);
//! dev-dependencies do not.

use serde_json::Value;
use std::collections::{BTreeSet, HashMap};
use std::process::Command;

/// (package, names that must not appear among its transitive dependencies, and why).
const RULES: &[(&str, &[&str], &str)] = &[
    (
        "graspdb-builder",
        &[
            "sled",
            "graspdb-store",
            "indicatif",
            "graspdb-query",
            "graspdb-client",
            "graspdb-app",
            "graspdb-fixtures",
            "graspdb-test-records",
        ],
        "builder is geometry only: no store, no progress bars, no service",
    ),
    (
        "graspdb-client",
        &[
            "sled",
            "parry3d-f64",
            "qhull",
            "rayon",
            "graspdb-store",
            "graspdb-builder",
            "graspdb-query",
        ],
        "a robot linking the client links no store, no geometry and no thread pool",
    ),
    (
        "graspdb-query",
        &["graspdb-builder", "parry3d-f64", "qhull"],
        "the server never links the geometry pipeline",
    ),
    (
        "graspdb-schema",
        &["sled", "graspdb-store", "iceoryx2", "parry3d-f64", "rayon"],
        "schema holds plain types and does no I/O",
    ),
    (
        "graspdb",
        &["graspdb-fixtures", "graspdb-test-records"],
        "test meshes, test records and the shared-data finder are for tests only, never in the binary",
    ),
    (
        "graspdb-app",
        &["graspdb-fixtures", "graspdb-test-records"],
        "test meshes, test records and the shared-data finder are for tests only",
    ),
];

fn host_triple() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc)
        .arg("-vV")
        .output()
        .expect("run rustc -vV");
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| l.strip_prefix("host: "))
        .expect("rustc -vV names the host")
        .to_string()
}

fn metadata() -> Value {
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml");
    let out = Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--locked",
            "--manifest-path",
            manifest,
        ])
        .args(["--filter-platform", &host_triple()])
        .output()
        .expect("run cargo metadata");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// Every package name that `root` links: its normal and build dependencies, transitively.
fn linked(meta: &Value, root: &str) -> BTreeSet<String> {
    let name_of: HashMap<&str, &str> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["id"].as_str().unwrap(), p["name"].as_str().unwrap()))
        .collect();
    let nodes: HashMap<&str, &Value> = meta["resolve"]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| (n["id"].as_str().unwrap(), n))
        .collect();
    let root_id = *name_of
        .iter()
        .find(|(_, name)| **name == root)
        .unwrap_or_else(|| panic!("no package {root} in the workspace"))
        .0;
    let mut seen = BTreeSet::new();
    let mut stack = vec![root_id];
    while let Some(id) = stack.pop() {
        for dep in nodes[id]["deps"].as_array().unwrap() {
            let linked = dep["dep_kinds"]
                .as_array()
                .unwrap()
                .iter()
                .any(|k| k["kind"].as_str() != Some("dev"));
            let dep_id = dep["pkg"].as_str().unwrap();
            if linked && seen.insert(name_of[dep_id].to_string()) {
                stack.push(dep_id);
            }
        }
    }
    seen
}

#[test]
fn each_crate_links_only_what_the_dependency_rule_allows() {
    let meta = metadata();
    let mut broken = Vec::new();
    for (package, forbidden, why) in RULES {
        let deps = linked(&meta, package);
        // A rule that names a crate the graph never mentions still guards against its arrival;
        // but a package with no dependencies at all means the walk itself is broken.
        assert!(!deps.is_empty(), "{package}: no dependencies found");
        for f in *forbidden {
            if deps.contains(*f) {
                broken.push(format!("{package} links {f} ({why})"));
            }
        }
    }
    assert!(
        broken.is_empty(),
        "dependency rule broken:\n{}",
        broken.join("\n")
    );
}

#[test]
fn the_walk_sees_known_dependencies() {
    // Guards the test itself: a walk that found nothing would pass every rule above.
    let meta = metadata();
    assert!(linked(&meta, "graspdb-client").contains("iceoryx2"));
    assert!(linked(&meta, "graspdb-query").contains("graspdb-client"));
    assert!(linked(&meta, "graspdb-builder").contains("parry3d-f64"));
}
