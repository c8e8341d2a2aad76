//! The Python client (`clients/python`) from a fresh virtual environment against a real
//! `graspdb serve`: `pip install clients/python` (which fetches PyPI's `iceoryx2==0.10.0`),
//! then `python -m graspdb_client query --json` must print the grasps of the direct
//! `graspdb query --json` for several filter combinations, object poses and approach cones
//! included, with the same keys and values (f32 rounding aside) for every field it prints.
//! Its ctypes mirrors must have the Rust layout, and its hand descriptions the store's hand.
//! It must connect past the debris of a peer killed inside iceoryx2's service creation.
//!
//! Needs `python3` with `venv` (`scripts/setup.sh` installs it) and access to PyPI; without
//! `python3` the test is skipped with a printed reason.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::cli::json;
use crate::common::json_close;
use crate::common::served_store;

use served_store::BIN;

fn python3() -> Option<PathBuf> {
    let ok = Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then(|| PathBuf::from("python3"))
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        if name == "build" || name == "__pycache__" || name.to_string_lossy().ends_with(".egg-info")
        {
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(&name));
        } else {
            std::fs::copy(e.path(), to.join(&name)).unwrap();
        }
    }
}

/// A fresh venv with clients/python installed; returns its interpreter.
fn venv(dir: &Path) -> PathBuf {
    let python = python3().unwrap();
    let st = Command::new(&python)
        .args(["-m", "venv"])
        .arg(dir)
        .status()
        .unwrap();
    assert!(
        st.success(),
        "python3 -m venv failed: install python3-venv (scripts/setup.sh does)"
    );
    // pip builds in the source directory (build/, *.egg-info): give it a copy, so the test
    // writes nothing into the repository.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("clients/python");
    let pkg = dir.with_file_name("graspdb-client-src");
    copy_dir(&src, &pkg);
    let out = Command::new(dir.join("bin/pip"))
        .args(["install", "--quiet", "--disable-pip-version-check"])
        .arg(&pkg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "pip install {} failed (needs PyPI for iceoryx2==0.10.0): {}",
        pkg.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    dir.join("bin/python")
}

/// The strings of a JSON array, or with `key` the `key` field of each of its objects.
fn strs<'a>(array: &'a Value, key: Option<&str>) -> Vec<&'a str> {
    array
        .as_array()
        .unwrap()
        .iter()
        .map(|v| key.map_or(v, |k| &v[k]).as_str().unwrap())
        .collect()
}

#[test]
fn python_client_in_a_fresh_venv_matches_the_direct_query() {
    if python3().is_none() {
        eprintln!("skipped: no python3 (scripts/setup.sh installs it)");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let python = venv(&tmp.path().join("venv"));
    let (store, service, _server) = served_store::serve_three_objects(tmp.path(), "python");

    let pose = "0.3,-0.2,0.5,0,0,0.3826834,0.9238795";
    let combos: Vec<Vec<&str>> = vec![
        vec!["--object", "thing0", "--hand", "duo"],
        vec![
            "--object",
            "thing1",
            "--hand",
            "duo",
            "-k",
            "5",
            "--stable-only",
        ],
        vec![
            "--object",
            "thing2",
            "--preshape",
            "closed",
            "--min-epsilon",
            "-0.01",
            "-k",
            "32",
        ],
        vec!["--object", "thing1", "--object-pose", pose, "-k", "7"],
        vec![
            "--object",
            "thing1",
            "--hand",
            "duo",
            "--object-pose",
            pose,
            "--approach",
            "0,0,-1",
            "--max-angle",
            "120",
            "--stable-only",
        ],
        vec![
            "--object",
            "thing2",
            "--approach",
            "1,0.2,0",
            "--max-angle",
            "80",
            "-k",
            "12",
        ],
    ];
    let mut nonempty = 0;
    for args in &combos {
        let what = args.join(" ");
        let direct = json(
            &Command::new(BIN)
                .args(["query", "--store"])
                .arg(&store)
                .args(args)
                .arg("--json")
                .output()
                .unwrap(),
        );
        let py = json(
            &Command::new(&python)
                .args(["-m", "graspdb_client", "query", "--service", &service])
                .args(args)
                .arg("--json")
                .output()
                .unwrap(),
        );
        json_close::assert_wire_fields(&direct, &py, &what);
        if !direct["grasps"].as_array().unwrap().is_empty() {
            nonempty += 1;
        }
    }
    assert!(nonempty >= 5, "only {nonempty} combinations select grasps");

    // Status errors are reported, not crashed on: exit 1 and the status named.
    let out = Command::new(&python)
        .args(["-m", "graspdb_client", "query", "--service", &service])
        .args(["--object", "nothing", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown object"));

    // The hand description is the store's hand, in wire order.
    let h = json(
        &Command::new(&python)
            .args([
                "-m",
                "graspdb_client",
                "describe-hand",
                "--service",
                &service,
            ])
            .output()
            .unwrap(),
    );
    let duo = served_store::hand();
    assert_eq!(h["name"], "duo");
    assert_eq!(h["root_link"], duo.root.as_str());
    let duo_joints: Vec<&str> = duo.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(strs(&h["joints"], Some("name")), duo_joints);
    let duo_preshapes: Vec<&str> = duo.preshapes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(strs(&h["preshapes"], None), duo_preshapes);
    assert_eq!(
        h["joints"][0]["lower"],
        duo.joints[0].limits[0] as f32 as f64
    );
}

/// `expr` (Python, over the module `m`) evaluated on the client's `wire.py`, as JSON. wire.py
/// imports only ctypes: loaded by path, it needs no venv (the package needs iceoryx2).
fn wire_py(python: &Path, expr: &str) -> Value {
    let wire = Path::new(env!("CARGO_MANIFEST_DIR")).join("clients/python/graspdb_client/wire.py");
    let out = Command::new(python)
        .arg("-c")
        .arg(format!(
            "import importlib.util as u, json, sys\n\
             s = u.spec_from_file_location('wire', sys.argv[1])\n\
             m = u.module_from_spec(s); s.loader.exec_module(m)\n\
             print(json.dumps({expr}))"
        ))
        .arg(&wire)
        .output()
        .unwrap();
    json(&out)
}

/// The Python client's names of status and `detail` codes cover exactly the codes the Rust
/// types define: a code added on one side only would reach a Python user as a bare number.
#[test]
fn python_wire_code_names_cover_exactly_the_rust_codes() {
    let Some(python) = python3() else {
        eprintln!("skipped: no python3");
        return;
    };
    use graspdb_schema::ipc::{DamagedRecord, RequestError, Status};
    let py = wire_py(
        &python,
        "{'status': sorted(m.STATUS_NAMES), 'detail': sorted(m.DETAIL_NAMES), \
         'damaged': sorted(m.DAMAGED_NAMES)}",
    );
    let codes = |defined: &dyn Fn(u32) -> bool| -> Value {
        serde_json::json!((0..256).filter(|&c| defined(c)).collect::<Vec<u32>>())
    };
    assert_eq!(py["status"], codes(&|c| Status::from_code(c).is_some()));
    assert_eq!(
        py["detail"],
        codes(&|c| RequestError::from_code(c).is_some())
    );
    assert_eq!(
        py["damaged"],
        codes(&|c| DamagedRecord::from_code(c).is_some())
    );
}

/// The ctypes mirrors have exactly the Rust layout (offset and size of every field).
#[test]
fn python_wire_mirrors_have_the_rust_layout() {
    let Some(python) = python3() else {
        eprintln!("skipped: no python3");
        return;
    };
    let py = wire_py(&python, "m.layout()");
    use graspdb_schema::ipc::*;
    use std::mem::{align_of, offset_of, size_of, size_of_val};
    macro_rules! check {
        ($t:ty, $v:expr; $($f:ident),*) => {{
            let name = stringify!($t);
            let table = &py[name];
            assert_eq!(
                table["__size__"],
                serde_json::json!([size_of::<$t>(), align_of::<$t>()]),
                "{name} size/alignment"
            );
            let n = table.as_object().unwrap().len() - 1;
            let mut fields = 0;
            $(
                fields += 1;
                assert_eq!(
                    table[stringify!($f)],
                    serde_json::json!([offset_of!($t, $f), size_of_val(&$v.$f)]),
                    "{name}.{}", stringify!($f)
                );
            )*
            assert_eq!(n, fields, "{name}: field count");
        }};
    }
    let r = QueryRequest::new(0, "x", 1).unwrap();
    check!(QueryRequest, r; version, flags, request_id, object, hand, preshape, k, min_epsilon,
        object_translation, object_rotation, approach_axis, approach_max_angle, kind);
    let rep = QueryReply::empty(0, Status::Ok);
    check!(QueryReply, rep; version, status, request_id, generation, detail, count, matched,
        joint_count, kind, reserved, store_id, body);
    let g = ReplyGrasp::ZERO;
    check!(ReplyGrasp, g; grasp_id, rank, preshape_index, preshape, translation, rotation,
        joints, dissimilarity, epsilon, stable, contact_count, approach);
    let mut rep = rep;
    let h = *rep.hand_mut();
    check!(HandDescription, h; name, root_link, joint_count, preshape_count, link_count,
        reserved, joints, preshapes, links);
    let j = h.joints[0];
    check!(HandJoint, j; name, joint_type, lower, upper, mimic, mimic_multiplier, mimic_offset);
}

/// A peer SIGKILLed inside iceoryx2's service creation leaves an empty segment that a node
/// with iceoryx2's default cleanup hangs on forever (the Python client made such a node):
/// `clients/python/tests/half_created_service.py` makes that debris in a private namespace
/// and reports; the client must connect within its bound and remove the debris.
#[test]
fn python_client_hung_on_a_killed_peers_half_created_service() {
    if python3().is_none() {
        eprintln!("skipped: no python3 (scripts/setup.sh installs it)");
        return;
    }
    if !Path::new("/dev/shm").is_dir() {
        eprintln!("skipped: no /dev/shm (POSIX shared memory is elsewhere on this system)");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let python = venv(&tmp.path().join("venv"));
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("clients/python/tests/half_created_service.py");
    let prefix = format!("iox2py{}_", std::process::id());
    let r = json(
        &Command::new(&python)
            .arg(&script)
            .arg(&prefix)
            .output()
            .unwrap(),
    );
    assert_eq!(r["creator"], "graspdb-ready", "{r}");
    assert_eq!(r["dynamic_segments"], 1, "{r}");
    if let Some(default) = r.get("default_node") {
        // As root the debris is the real thing: a default node hangs on it.
        assert_eq!(
            default, "hung",
            "a default node was made despite the debris: the reproduction no longer \
             reproduces iceoryx2's unbounded wait (a newer iceoryx2?): {r}"
        );
    }
    assert_eq!(r["client"], "graspdb-connected", "the client hung: {r}");
    assert_eq!(
        r["debris_left"], false,
        "the empty segment was not removed: {r}"
    );
}
