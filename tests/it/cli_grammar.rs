//! One command-line grammar: every command's `--help` shows it; `-k N` and `--top N` agree;
//! the old `--max-angle` spelling still works; refused names list the valid ones; zero grasps
//! print the stored reason; `build --json` is a summary. And a closed stdout is not a crash:
//! every command that prints to stdout exits quietly (status 0, no panic) when its reader is
//! gone (`graspdb query ... --json | head -c 100`).

use crate::common::cli::{graspdb, json, ok, plan, run, stderr, stdout};
use crate::common::test_store::put_objects;
use graspdb_schema::store_records::GraspSet;
use graspdb_schema::Grasp;
use graspdb_store::StoreWriter;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

use graspdb_test_records as test_records;

const REASON: &str = "no stable grasp: a reason the build recorded";

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A folder under `dir` holding a copy of the demo box, to build from.
fn demo_box_folder(dir: &Path) -> PathBuf {
    let objects = dir.join("objects");
    std::fs::create_dir(&objects).unwrap();
    std::fs::copy(
        repo("data/objects/demo_box.obj"),
        objects.join("demo_box.obj"),
    )
    .unwrap();
    objects
}

/// A grasp of the duo hand (one joint, at 0).
fn grasp(stable: bool, epsilon: f64, ds: f64) -> Grasp {
    Grasp {
        joints: vec![0.0],
        ..test_records::grasp("open", stable, epsilon, ds)
    }
}

/// A store with hand "duo" (preshape "open"), object "cube" with five grasps and object
/// "sphere" with none (and a stored reason).
fn write_store(dir: &Path) {
    let w = StoreWriter::begin(dir).unwrap();
    w.put_hand(&test_records::duo_hand(&["open"])).unwrap();
    put_objects(&w, &["cube", "sphere"]);
    let set = |object: &str, grasps, reasons| GraspSet {
        reasons,
        ..test_records::grasp_set(object, "duo", "open", grasps)
    };
    let grasps = vec![
        grasp(false, 0.0, 0.1),
        grasp(true, 0.02, 0.5),
        grasp(true, 0.05, 0.9),
        grasp(true, 0.05, 0.3),
        grasp(false, 0.0, 0.05),
    ];
    w.put_results(&set("cube", grasps, vec![]), &[]).unwrap();
    w.put_results(&set("sphere", vec![], vec![REASON.into()]), &[])
        .unwrap();
    w.commit(&test_records::metadata(&[("duo", &["open"])]))
        .unwrap();
}

#[test]
fn every_command_help_shows_the_grammar() {
    let commands = [
        "build",
        "list",
        "query",
        "serve",
        "hand-mesh",
        "inspect",
        "match",
        "plan",
        "quality",
        "bench",
        "merge",
        "export",
        "render",
    ];
    for c in commands {
        let help = stdout(ok(&run(&[c, "--help"])));
        for want in [
            "Grammar shared by every command",
            "-k N, --top N",
            "--hand FILE|NAME",
        ] {
            assert!(help.contains(want), "{c} --help lacks {want:?}:\n{help}");
        }
    }
    let help = stdout(ok(&run(&["query", "--help"])));
    assert!(help.contains("--max-angle-deg"), "{help}");
    assert!(help.contains("--top"), "{help}");
}

/// `graspdb query --store STORE --object cube --json EXTRA…`, parsed.
fn cube_query_json(store: &str, extra: &[&str]) -> serde_json::Value {
    let base = ["query", "--store", store, "--object", "cube", "--json"];
    json(&run(&[&base[..], extra].concat()))
}

#[test]
fn k_and_top_agree_and_rank_is_the_index_order() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let store = dir.path().to_str().unwrap();
    let k = cube_query_json(store, &["-k", "3"]);
    let top = cube_query_json(store, &["--top", "3"]);
    assert_eq!(k, top);
    // Stable first, ε descending, Ds ascending: (0.05, 0.3), (0.05, 0.9), (0.02, 0.5).
    let got: Vec<(f64, f64)> = k["grasps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| {
            (
                g["epsilon"].as_f64().unwrap(),
                g["dissimilarity"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(got, vec![(0.05, 0.3), (0.05, 0.9), (0.02, 0.5)]);
}

#[test]
fn old_max_angle_spelling_is_an_alias_of_max_angle_deg() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let store = dir.path().to_str().unwrap();
    let cone = ["--approach", "0,0,-1"];
    let a = cube_query_json(store, &[&cone[..], &["--max-angle", "120"]].concat());
    let b = cube_query_json(store, &[&cone[..], &["--max-angle-deg", "120"]].concat());
    assert_eq!(a, b);
}

#[test]
fn refused_names_list_the_valid_ones() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let store = dir.path().to_str().unwrap();
    let q = ["query", "--store", store];
    let e = stderr(&run(
        &[&q[..], &["--object", "cube", "--preshape", "fist"]].concat()
    ));
    assert!(e.contains("fist") && e.contains("open"), "{e}");
    let e = stderr(&run(&[&q[..], &["--object", "cueb"]].concat()));
    assert!(e.contains("did you mean") && e.contains("cube"), "{e}");
    let e = stderr(&run(
        &[&q[..], &["--object", "cube", "--hand", "trio"]].concat()
    ));
    assert!(e.contains("trio") && e.contains("duo"), "{e}");
    // Without a store: the hand's preshapes, and the known hands.
    let mesh = repo("data/objects/demo_box.obj");
    let mesh = mesh.to_str().unwrap();
    let o = plan(mesh, "sah", "fist_xyz", &[]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("fist_xyz") && e.contains("cylindrical"), "{e}");
    let o = plan(mesh, "no_such_hand", "x", &[]);
    let e = stderr(&o);
    assert!(e.contains("no_such_hand") && e.contains("sah"), "{e}");
}

#[test]
fn zero_grasps_print_the_stored_reason() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let store = dir.path().to_str().unwrap();
    let o = run(&["query", "--store", store, "--object", "sphere"]);
    let text = stdout(ok(&o));
    assert!(text.contains(REASON), "{text}");
}

#[test]
fn query_text_table_shows_the_rotation() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let store = dir.path().to_str().unwrap();
    let text = stdout(ok(&run(&["query", "--store", store, "--object", "cube"])));
    let header = text.lines().find(|l| l.starts_with("rank")).unwrap();
    for col in ["epsilon", "Ds", "x", "qx", "qy", "qz", "qw"] {
        assert!(header.split_whitespace().any(|c| c == col), "{header}");
    }
}

/// Regression: a missing mesh was refused as "F: cannot read: No such file or directory (os
/// error 2): No such file or directory (os error 2)", because `main` printed the error chain
/// after a message that already quotes its source.
#[test]
fn missing_mesh_error_said_the_io_error_twice() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.obj");
    let o = graspdb()
        .args([
            "inspect",
            "--mesh",
            missing.to_str().unwrap(),
            "--vertex",
            "0",
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("missing.obj: cannot read"), "{e}");
    // What the OS says of the missing file, once.
    let os_text = std::fs::read(&missing).unwrap_err().to_string();
    assert_eq!(e.matches(&os_text).count(), 1, "{e}");
}

/// Runs the command with a stdout whose reading end is already closed: every write fails
/// with EPIPE.
fn run_with_closed_stdout(args: &[&str], cwd: &Path) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let child = graspdb()
        .args(args)
        .current_dir(cwd)
        .stdout(writer)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.wait_with_output().unwrap()
}

#[test]
fn closed_stdout_is_a_quiet_exit_for_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let store = dir.path().join("store");
    write_store(&store);
    let store = store.to_str().unwrap();
    let objects = demo_box_folder(dir.path());
    let mesh = repo("data/objects/demo_box.obj");
    let mesh = mesh.to_str().unwrap();
    let contacts = dir.path().join("contacts.json");
    std::fs::write(
        &contacts,
        r#"[{"point":[1,0,0],"normal":[1,0,0]},{"point":[-1,0,0],"normal":[-1,0,0]},
            {"point":[0,1,0],"normal":[0,1,0]},{"point":[0,-1,0],"normal":[0,-1,0]}]"#,
    )
    .unwrap();
    let urdf = dir.path().join("jaw.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="jaw">
  <link name="palm"><collision><geometry><box size="0.08 0.08 0.02"/></geometry></collision></link>
  <link name="finger"><collision><origin xyz="0 0 0.03"/><geometry><box size="0.02 0.02 0.06"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="palm"/><child link="finger"/><origin xyz="0.03 0 0.01"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
</robot>"#,
    )
    .unwrap();
    let imported = dir.path().join("jaw.toml");
    let built = dir.path().join("built");
    let merged = dir.path().join("merged");
    let ply = dir.path().join("hand.ply");
    let quick = ["--samples", "40"];
    let import = [
        "hand-import",
        "--urdf",
        urdf.to_str().unwrap(),
        "--out",
        imported.to_str().unwrap(),
    ];
    let commands: Vec<Vec<&str>> = vec![
        vec!["list", "--store", store],
        vec!["list", "--store", store, "--json"],
        // Regression: verify printed with `println!`, which panics on a closed stdout.
        vec!["verify", "--store", store],
        vec!["verify", "--store", store, "--json"],
        vec!["query", "--store", store, "--object", "cube"],
        vec!["query", "--store", store, "--object", "cube", "--json"],
        vec!["query", "--store", store, "--object", "sphere"],
        vec!["inspect", "--mesh", mesh, "--vertex", "0", "--json"],
        vec!["inspect", "--mesh", mesh, "--vertex", "0"],
        vec![
            "quality",
            "--contacts",
            contacts.to_str().unwrap(),
            "--json",
        ],
        vec!["quality", "--contacts", contacts.to_str().unwrap()],
        vec![
            "hand-mesh",
            "--hand",
            "sah",
            "--preshape",
            "cylindrical",
            "--out",
            ply.to_str().unwrap(),
            "--json",
        ],
        [
            &[
                "match",
                "--mesh",
                mesh,
                "--hand",
                "sah",
                "--preshape",
                "cylindrical",
            ][..],
            &quick,
        ]
        .concat(),
        [
            &[
                "plan",
                "--mesh",
                mesh,
                "--preshape",
                "cylindrical",
                "--json",
            ][..],
            &quick,
            &["--candidates", "2"],
        ]
        .concat(),
        [
            &["build", "--store", built.to_str().unwrap(), "--objects"][..],
            &[objects.to_str().unwrap(), "--preshape", "cylindrical"],
            &quick,
        ]
        .concat(),
        vec![
            "merge",
            "--into",
            merged.to_str().unwrap(),
            built.to_str().unwrap(),
        ],
        import.to_vec(),
        [&import[..], &["--json"]].concat(),
    ];
    for args in &commands {
        let o = run_with_closed_stdout(args, dir.path());
        let err = stderr(&o);
        assert!(
            o.status.success() && !err.contains("panicked"),
            "graspdb {}: {:?}\n{err}",
            args.join(" "),
            o.status
        );
        assert!(!err.contains("error"), "graspdb {}: {err}", args.join(" "));
    }
}

#[test]
fn build_json_is_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let objects = demo_box_folder(dir.path());
    let store = dir.path().join("store");
    let o = run(&[
        "build",
        "--store",
        store.to_str().unwrap(),
        "--objects",
        objects.to_str().unwrap(),
        "--preshape",
        "cylindrical",
        "--samples",
        "40",
        "--json",
    ]);
    let v = json(&o);
    for key in [
        "generation",
        "objects",
        "objects_skipped",
        "units_built",
        "units_skipped",
        "grasps",
        "stable",
        "failed",
        "wall_seconds",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    assert_eq!(v["objects"], 1);
    assert_eq!(v["units_built"], 1);
}
