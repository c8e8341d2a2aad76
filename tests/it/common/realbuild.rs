//! Helpers for the tests that run the real `graspdb` binary with the real geometry stages
//! (`build_kill9.rs`, `build_bad_inputs.rs`, `shard_merge.rs`, `build_cli.rs`): small inputs,
//! running the binary, and a comparable snapshot of a store through `list --json` and
//! `query --json`.

pub use super::cli::{run, stderr};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Samples per object: small, so that a build takes about a second in the test profile.
pub const SAMPLES: &str = "40";
/// The one SAH preshape built. With it, at 40 samples, the demo mug gets a grasp; the bottle
/// and the box get none (issue 14: since the SAH's thumb no longer passes through the
/// forefinger, the `cylindrical` hand patch matches no bottle patch at 40 to 1000 samples, and
/// the box's placements have no penetration-free palm pose, as before), so the mug is what
/// gives these stores grasps.
pub const PRESHAPE: &str = "cylindrical";

/// The project's own demo objects used as inputs (OBJ and OFF, both of which allow `#`
/// comments, so a test can change a file's bytes without changing its geometry). The mug is
/// written as OFF from the same procedural mesh as data/objects/demo_mug.ply (binary PLY
/// cannot take a trailing comment).
pub const DEMO_OBJECTS: [&str; 3] = ["demo_bottle.off", "demo_box.obj", "demo_mug.off"];

/// The demo mug (`graspdb_fixtures::demo_objects::mug`, the mesh of
/// data/objects/demo_mug.ply) as OFF text.
fn demo_mug_off() -> Vec<u8> {
    use std::fmt::Write;
    let m = graspdb_fixtures::demo_objects::mug();
    let mut s = format!("OFF\n{} {} 0\n", m.positions.len(), m.triangles.len());
    for p in &m.positions {
        let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    s.into_bytes()
}

/// The bytes of demo object `f` (one of [`DEMO_OBJECTS`]): the file in `data/objects`, or the
/// generated OFF of the demo mug.
pub fn demo_object_bytes(f: &str) -> Vec<u8> {
    if f == "demo_mug.off" {
        demo_mug_off()
    } else {
        std::fs::read(repo_file(&format!("data/objects/{f}"))).unwrap()
    }
}

pub fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Copies the demo objects into `dir` (created), each followed by `# variant N` when
/// `variant` is given; returns the object names (file stems).
pub fn write_demo_objects(dir: &Path, variant: Option<u32>) -> Vec<String> {
    std::fs::create_dir_all(dir).unwrap();
    let mut names = Vec::new();
    for f in DEMO_OBJECTS {
        let mut bytes = demo_object_bytes(f);
        if let Some(v) = variant {
            if !bytes.ends_with(b"\n") {
                bytes.push(b'\n');
            }
            bytes.extend_from_slice(format!("# variant {v}\n").as_bytes());
        }
        std::fs::write(dir.join(f), bytes).unwrap();
        names.push(f.rsplit_once('.').unwrap().0.to_string());
    }
    names.sort();
    names
}

/// The demo objects copied into `dir/objects` ([`write_demo_objects`]): (folder, names).
pub fn demo_objects_in(dir: &Path) -> (PathBuf, Vec<String>) {
    let objects = dir.join("objects");
    let names = write_demo_objects(&objects, None);
    (objects, names)
}

/// A store built in `dir/store` from the demo objects copied to `dir/objects` (asserting that
/// the build succeeded): (objects folder, store).
pub fn built_demo_store(dir: &Path) -> (PathBuf, PathBuf) {
    let (objects, _) = demo_objects_in(dir);
    let store = dir.join("store");
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    (objects, store)
}

/// A `graspdb build` command as these tests run it: the SAH hand from the repository, one
/// preshape, few samples, two threads; `extra` is appended.
pub fn build_command(store: &Path, objects: &Path, extra: &[&str]) -> Command {
    build_command_with_hand(store, objects, &repo_file("data/hands/sah.toml"), extra)
}

/// A [`build_command`] with the hand file `hand` in place of the SAH.
pub fn build_command_with_hand(
    store: &Path,
    objects: &Path,
    hand: &Path,
    extra: &[&str],
) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_graspdb"));
    c.arg("build")
        .arg("--store")
        .arg(store)
        .arg("--objects")
        .arg(objects)
        .arg("--hand")
        .arg(hand)
        .args(["--preshape", PRESHAPE, "--samples", SAMPLES, "--jobs", "2"])
        .args(extra);
    c
}

/// Runs a [`build_command`] to the end.
pub fn build(store: &Path, objects: &Path, extra: &[&str]) -> Output {
    build_command(store, objects, extra).output().unwrap()
}

/// `graspdb list --json`, parsed; panics with stderr if it fails.
pub fn list_json(store: &Path) -> Value {
    let out = run(&["list", "--store", store.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "list failed: {}", stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `graspdb query --json` of every grasp of `object` (k large), parsed.
pub fn query_json(store: &Path, object: &str) -> Value {
    let out = run(&[
        "query",
        "--store",
        store.to_str().unwrap(),
        "--object",
        object,
        "-k",
        "100000",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "query {object} failed: {}",
        stderr(&out)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `query_json` without what differs between stores holding the same grasps: the generation
/// that answered and the store's identity.
pub fn query_content(store: &Path, object: &str) -> Value {
    let mut q = query_json(store, object);
    if let Some(o) = q.as_object_mut() {
        o.remove("generation");
        o.remove("store_id");
    }
    q
}

/// What two stores holding the same data must agree on, as the reader sees it: `list --json`
/// without the generation number, the store's identity and the last build's timings, and `query --json` of every
/// listed object without its generation and store identity.
#[derive(Debug, PartialEq)]
pub struct Snapshot {
    pub list: Value,
    pub queries: BTreeMap<String, Value>,
}

pub fn object_names(list: &Value) -> Vec<String> {
    list["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap().to_string())
        .collect()
}

pub fn snapshot(store: &Path) -> Snapshot {
    let mut list = list_json(store);
    let obj = list.as_object_mut().unwrap();
    // What a build produced, not when or how fast: the generation, the build's metadata and
    // each object's stage timings differ between equal stores.
    obj.remove("generation");
    obj.remove("store_id");
    obj.remove("build");
    for o in obj["objects"].as_array_mut().unwrap() {
        o.as_object_mut().unwrap().remove("timings");
    }
    let mut queries = BTreeMap::new();
    for name in object_names(&list) {
        queries.insert(name.clone(), query_content(store, &name));
    }
    Snapshot { list, queries }
}

/// Total grasps over the listed objects.
pub fn total_grasps(list: &Value) -> u64 {
    list["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["grasps"].as_u64().unwrap())
        .sum()
}
