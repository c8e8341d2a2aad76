//! Running the graspdb binary, after ripgrep's `tests/util.rs`: the one way the CLI tests start
//! it, read what it printed and the files it wrote, and write the mesh files it reads.

use graspdb_builder::mesh::SurfaceMesh;
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

/// The graspdb binary this test run built.
const BIN: &str = env!("CARGO_BIN_EXE_graspdb");

/// A command for the binary, to add arguments, a working directory or pipes to.
pub fn graspdb() -> Command {
    Command::new(BIN)
}

/// Runs the binary with `args` to the end.
pub fn run(args: &[&str]) -> Output {
    graspdb().args(args).output().unwrap()
}

/// Runs `graspdb plan --mesh MESH --hand HAND --preshape PRESHAPE EXTRA…` to the end.
pub fn plan(mesh: &str, hand: &str, preshape: &str, extra: &[&str]) -> Output {
    let args = [
        "plan",
        "--mesh",
        mesh,
        "--hand",
        hand,
        "--preshape",
        preshape,
    ];
    run(&[&args[..], extra].concat())
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `o`, after asserting that the command succeeded (its status, stdout and stderr in the
/// message otherwise).
pub fn ok(o: &Output) -> &Output {
    assert!(
        o.status.success(),
        "status {:?}\nstdout {}\nstderr {}",
        o.status,
        stdout(o),
        stderr(o)
    );
    o
}

/// Stdout of a command that succeeded, parsed as JSON.
pub fn json(o: &Output) -> Value {
    serde_json::from_slice(&ok(o).stdout).unwrap()
}

/// The names of the nodes of the glTF binary file at `path`, in file order.
pub fn glb_node_names(path: &Path) -> Vec<String> {
    let gltf = gltf::Gltf::from_slice(&std::fs::read(path).unwrap()).unwrap();
    gltf.nodes()
        .map(|n| n.name().unwrap().to_string())
        .collect()
}

/// Runs `graspdb ARGS --mesh MESH` with MESH an OFF file `dir/name` that promises 3 vertices
/// and a face but holds two vertices, and asserts that it fails naming the file.
pub fn assert_truncated_mesh_refused(dir: &Path, name: &str, args: &[&str]) {
    let mesh = dir.join(name);
    std::fs::write(&mesh, "OFF\n3 1 0\n0 0 0\n1 0 0\n").unwrap();
    let o = graspdb()
        .args(args)
        .arg("--mesh")
        .arg(&mesh)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains(name), "{err}");
}

/// Writes `m` to `path` as OFF.
pub fn write_off(path: &Path, m: &SurfaceMesh) {
    let mut text = format!("OFF\n{} {} 0\n", m.positions.len(), m.triangles.len());
    for p in &m.positions {
        text += &format!("{} {} {}\n", p.x, p.y, p.z);
    }
    for t in &m.triangles {
        text += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    std::fs::write(path, text).unwrap();
}
