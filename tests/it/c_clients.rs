//! The C ABI (`libgraspdb_client.so`, `clients/c/graspdb_client.h`) and the C++ wrapper
//! (`clients/cpp/graspdb_client.hpp`) with the system `cc` and `c++`: the header's layout
//! and code constants equal the Rust ones (a compiled C program prints `offsetof`/`sizeof` of
//! every field and the value of every code constant), and the C and C++ examples, run against
//! a real `graspdb serve`, print the grasps of the direct `graspdb query --json`. Skipped, with
//! the reason, when a compiler is missing (`scripts/setup.sh` installs them).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::cli::json;
use crate::common::json_close;
use crate::common::served_store;

use served_store::BIN;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A directory for the compiled programs: under cargo's target tmp dir, where the test binaries
/// themselves run, because the system temp dir may be mounted noexec.
fn exe_dir() -> tempfile::TempDir {
    tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap()
}

fn have(tool: &str) -> bool {
    Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The directory holding `libgraspdb_client.so`: cargo builds the client crate's cdylib with
/// the test's dependencies (into `deps/`, beside this test binary); if it is not there, it is
/// built with `cargo build -p graspdb-client`.
fn cdylib_dir() -> PathBuf {
    let deps = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    if deps.join("libgraspdb_client.so").exists() {
        return deps;
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let st = Command::new(cargo)
        .args(["build", "-p", "graspdb-client"])
        .current_dir(root())
        .status()
        .unwrap();
    assert!(st.success(), "cargo build -p graspdb-client failed");
    let dir = deps.parent().unwrap().to_path_buf();
    assert!(
        dir.join("libgraspdb_client.so").exists(),
        "{}",
        dir.display()
    );
    dir
}

fn compile(compiler: &str, args: &[&str], source: &Path, out: &Path, lib: Option<&Path>) {
    let mut cmd = Command::new(compiler);
    cmd.args(args)
        .arg("-I")
        .arg(root().join("clients/c"))
        .arg("-I")
        .arg(root().join("clients/cpp"))
        .arg(source)
        .arg("-o")
        .arg(out);
    if let Some(dir) = lib {
        cmd.arg("-L")
            .arg(dir)
            .arg("-lgraspdb_client")
            .arg(format!("-Wl,-rpath,{}", dir.display()))
            .arg("-lm");
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{compiler} {}: {}",
        source.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn c_header_layout_and_codes_equal_the_rust_ones() {
    if !have("cc") {
        eprintln!("skipped: no cc (scripts/setup.sh installs it)");
        return;
    }
    let tmp = exe_dir();
    let exe = tmp.path().join("layout");
    compile(
        "cc",
        &["-std=c11", "-Wall", "-Werror"],
        &root().join("clients/c/layout.c"),
        &exe,
        None,
    );
    let out = Command::new(&exe).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let (code_lines, layout_lines): (Vec<&str>, Vec<&str>) =
        text.lines().partition(|l| l.starts_with("code "));
    let c: std::collections::BTreeMap<(String, String), (usize, usize)> = layout_lines
        .into_iter()
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (
                (w[0].to_string(), w[1].to_string()),
                (w[2].parse().unwrap(), w[3].parse().unwrap()),
            )
        })
        .collect();
    use graspdb_schema::ipc::*;
    use std::mem::{align_of, offset_of, size_of, size_of_val};
    let mut rust = std::collections::BTreeMap::new();
    macro_rules! rust {
        ($t:ty, $v:expr; $($f:ident),*) => {{
            let name = format!("graspdb_{}", stringify!($t));
            rust.insert((name.clone(), "__size__".to_string()), (size_of::<$t>(), align_of::<$t>()));
            $( rust.insert((name.clone(), stringify!($f).to_string()),
                (offset_of!($t, $f), size_of_val(&$v.$f))); )*
        }};
    }
    let r = QueryRequest::new(0, "x", 1).unwrap();
    rust!(QueryRequest, r; version, flags, request_id, object, hand, preshape, k, min_epsilon,
        object_translation, object_rotation, approach_axis, approach_max_angle, kind);
    let mut rep = QueryReply::empty(0, Status::Ok);
    rust!(QueryReply, rep; version, status, request_id, generation, detail, count, matched,
        joint_count, kind, reserved, store_id, body);
    let g = ReplyGrasp::ZERO;
    rust!(ReplyGrasp, g; grasp_id, rank, preshape_index, preshape, translation, rotation,
        joints, dissimilarity, epsilon, stable, contact_count, approach);
    let h = *rep.hand_mut();
    rust!(HandDescription, h; name, root_link, joint_count, preshape_count, link_count,
        reserved, joints, preshapes, links);
    let j = h.joints[0];
    rust!(HandJoint, j; name, joint_type, lower, upper, mimic, mimic_multiplier, mimic_offset);
    assert_eq!(
        c, rust,
        "clients/c/graspdb_client.h differs from schema/src/ipc.rs"
    );

    // Every code constant of the header has the Rust value (the ABI's error codes are
    // graspdb_client::ffi's).
    let c_codes: std::collections::BTreeMap<&str, i64> = code_lines
        .iter()
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (w[1], w[2].parse().unwrap())
        })
        .collect();
    use graspdb_client::ffi;
    let rust_codes: std::collections::BTreeMap<&str, i64> = [
        ("GRASPDB_PROTOCOL_VERSION", PROTOCOL_VERSION as i64),
        ("GRASPDB_NAME_LEN", NAME_LEN as i64),
        ("GRASPDB_MAX_K", MAX_K as i64),
        ("GRASPDB_MAX_JOINTS", MAX_JOINTS as i64),
        ("GRASPDB_MAX_PRESHAPES", MAX_PRESHAPES as i64),
        ("GRASPDB_MAX_LINKS", MAX_LINKS as i64),
        ("GRASPDB_FLAG_STABLE_ONLY", FLAG_STABLE_ONLY as i64),
        ("GRASPDB_FLAG_APPROACH_CONE", FLAG_APPROACH_CONE as i64),
        ("GRASPDB_FLAG_NOTIFY_REPLY", FLAG_NOTIFY_REPLY as i64),
        ("GRASPDB_KIND_GRASPS", RequestKind::Grasps as i64),
        (
            "GRASPDB_KIND_DESCRIBE_HAND",
            RequestKind::DescribeHand as i64,
        ),
        ("GRASPDB_JOINT_REVOLUTE", JOINT_REVOLUTE as i64),
        ("GRASPDB_JOINT_PRISMATIC", JOINT_PRISMATIC as i64),
        ("GRASPDB_JOINT_FIXED", JOINT_FIXED as i64),
        ("GRASPDB_OK", Status::Ok as i64),
        ("GRASPDB_UNKNOWN_OBJECT", Status::UnknownObject as i64),
        ("GRASPDB_UNKNOWN_HAND", Status::UnknownHand as i64),
        ("GRASPDB_BAD_REQUEST", Status::BadRequest as i64),
        ("GRASPDB_NOT_READY", Status::NotReady as i64),
        ("GRASPDB_UNKNOWN_PRESHAPE", Status::UnknownPreshape as i64),
        ("GRASPDB_DAMAGED", Status::Damaged as i64),
        ("GRASPDB_DAMAGED_GRASPS", DamagedRecord::Grasps as i64),
        ("GRASPDB_DAMAGED_HAND", DamagedRecord::Hand as i64),
        ("GRASPDB_DAMAGED_OBJECT", DamagedRecord::Object as i64),
        (
            "GRASPDB_E_INVALID_ARGUMENT",
            ffi::GRASPDB_E_INVALID_ARGUMENT as i64,
        ),
        ("GRASPDB_E_NO_SERVER", ffi::GRASPDB_E_NO_SERVER as i64),
        ("GRASPDB_E_TIMEOUT", ffi::GRASPDB_E_TIMEOUT as i64),
        ("GRASPDB_E_IPC", ffi::GRASPDB_E_IPC as i64),
        ("GRASPDB_E_PANIC", ffi::GRASPDB_E_PANIC as i64),
    ]
    .into_iter()
    .collect();
    assert_eq!(
        c_codes, rust_codes,
        "a code of clients/c/graspdb_client.h differs from the Rust one"
    );
}

#[test]
fn c_and_cpp_examples_match_the_direct_query() {
    if !have("cc") || !have("c++") {
        eprintln!("skipped: no cc or c++ (scripts/setup.sh installs them)");
        return;
    }
    let lib = cdylib_dir();
    let tmp = exe_dir();
    let c_exe = tmp.path().join("example_c");
    let cpp_exe = tmp.path().join("example_cpp");
    compile(
        "cc",
        &[
            "-std=c11",
            "-D_DEFAULT_SOURCE",
            "-Wall",
            "-Wextra",
            "-Werror",
        ],
        &root().join("clients/c/example.c"),
        &c_exe,
        Some(&lib),
    );
    compile(
        "c++",
        &["-std=c++17", "-Wall", "-Wextra", "-Werror"],
        &root().join("clients/cpp/example.cpp"),
        &cpp_exe,
        Some(&lib),
    );
    let (store, service, _server) = served_store::serve_three_objects(tmp.path(), "c");

    // (graspdb query flags, example flags)
    let pose_q = "0.3,-0.2,0.5,0,0,0.3826834,0.9238795";
    let pose_c = ["0.3", "-0.2", "0.5", "0", "0", "0.3826834", "0.9238795"];
    let combos: Vec<(&str, &str, Vec<&str>, Vec<&str>)> = vec![
        ("thing0", "10", vec![], vec![]),
        ("thing1", "5", vec!["--stable-only"], vec!["--stable-only"]),
        (
            "thing1",
            "7",
            vec![
                "--hand",
                "duo",
                "--object-pose",
                pose_q,
                "--approach",
                "0,0,-1",
                "--max-angle",
                "120",
            ],
            [
                &["--hand", "duo", "--pose"][..],
                &pose_c[..],
                &["--cone", "0", "0", "-1", "120"],
            ]
            .concat(),
        ),
    ];
    let mut nonempty = 0;
    for (object, k, qargs, cargs) in &combos {
        let direct: Value = json(
            &Command::new(BIN)
                .args(["query", "--store"])
                .arg(&store)
                .args(["--object", object, "-k", k, "--json"])
                .args(qargs)
                .output()
                .unwrap(),
        );
        for exe in [&c_exe, &cpp_exe] {
            let out = Command::new(exe)
                .args([service.as_str(), object, k])
                .args(cargs)
                .output()
                .unwrap();
            let got = json(&out);
            json_close::assert_wire_fields(
                &direct,
                &got,
                &format!("{} {object} {k} {}", exe.display(), cargs.join(" ")),
            );
        }
        if !direct["grasps"].as_array().unwrap().is_empty() {
            nonempty += 1;
        }
    }
    assert_eq!(nonempty, combos.len(), "a combination selected nothing");

    // A refused request is its status (unknown object: 1), not a crash.
    let out = Command::new(&cpp_exe)
        .args([service.as_str(), "nothing", "3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = Command::new(&c_exe)
        .args([service.as_str(), "nothing", "3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}
