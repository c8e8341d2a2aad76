//! One bad object costs only itself, within bounded memory; a bad hand costs the build before
//! anything is published (real binary, real stages).

use crate::common::cli::plan;
use crate::common::realbuild;
use realbuild::*;
use std::process::Output;

/// Asserts that the largest resident set of any child this process has waited for stayed
/// under 2 GiB.
fn assert_children_peak_rss_under_2_gib() {
    // SAFETY: getrusage only writes into the struct we pass.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let rss = u.ru_maxrss as u64 * 1024;
    assert!(rss < 2 << 30, "peak RSS {rss} bytes");
}

/// Asserts that `out` exited with `code` and that its stderr names every one of `parts`;
/// returns the stderr.
fn assert_exit_naming(out: &Output, code: i32, parts: &[&str]) -> String {
    let e = stderr(out);
    assert_eq!(out.status.code(), Some(code), "{e}");
    for part in parts {
        assert!(e.contains(part), "{part:?} in {e}");
    }
    e
}

/// Asserts that a batch build `out` failed in part (exit 3) with exactly one `failed:` line,
/// and that the line names every one of `parts`.
fn assert_one_failure_naming(out: &Output, parts: &[&str]) {
    let e = assert_exit_naming(out, 3, &[]);
    let failed: Vec<&str> = e.lines().filter(|l| l.starts_with("failed:")).collect();
    assert_eq!(failed.len(), 1, "{e}");
    for part in parts {
        assert!(failed[0].contains(part), "{part:?} in {e}");
    }
}

/// Appends to `s`, as OBJ, the closed outward-facing box with its lowest corner at `origin` and
/// edges `size`, whose first vertex is OBJ vertex number `first` (1-based).
fn push_box_obj(s: &mut String, origin: [f64; 3], size: [f64; 3], first: usize) {
    let [x0, y0, z0] = origin;
    let [w, d, h] = size;
    for z in [z0, z0 + h] {
        for (x, y) in [(x0, y0), (x0 + w, y0), (x0 + w, y0 + d), (x0, y0 + d)] {
            s.push_str(&format!("v {x} {y} {z}\n"));
        }
    }
    for f in [
        [1, 3, 2],
        [1, 4, 3],
        [5, 6, 7],
        [5, 7, 8],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 4, 8],
        [3, 8, 7],
        [4, 1, 5],
        [4, 5, 8],
    ] {
        let [a, b, c] = f.map(|i| i + first - 1);
        s.push_str(&format!("f {a} {b} {c}\n"));
    }
}

/// A closed cube of side `side` (file units), outward-facing, as OBJ.
fn cube_obj(side: f64) -> String {
    let mut s = String::from("# a 100 mm cube written in millimetres\n");
    push_box_obj(&mut s, [0.0; 3], [side; 3], 1);
    s
}

/// A millimetre cube in a batch of three fails alone, named, with the `--unit mm` hint; the
/// other two are built; peak RSS stays under 2 GiB (it used to abort the whole batch with a
/// 3 GiB allocation). With `--unit mm` the same cube is accepted as 0.1 m.
#[test]
fn millimetre_cube_fails_alone_naming_it_and_suggesting_unit_mm() {
    let t = tempfile::tempdir().unwrap();
    let (objects, _) = demo_objects_in(t.path());
    std::fs::write(objects.join("cube_mm.obj"), cube_obj(100.0)).unwrap();
    let store = t.path().join("store");
    assert_one_failure_naming(&build(&store, &objects, &[]), &["cube_mm.obj", "--unit mm"]);
    let list = list_json(&store);
    assert_eq!(
        object_names(&list),
        vec!["demo_bottle", "demo_box", "demo_mug"]
    );
    assert_children_peak_rss_under_2_gib();

    let mm = t.path().join("mm");
    std::fs::create_dir_all(&mm).unwrap();
    std::fs::write(mm.join("cube_mm.obj"), cube_obj(100.0)).unwrap();
    let out = build(&store, &mm, &["--unit", "mm"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let list = list_json(&store);
    let cube = list["objects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["name"] == "cube_mm")
        .unwrap();
    assert_eq!(cube["object_scale"], 0.001);
}

/// A FIFO named `*.obj`, an input over the size limit and a name longer than the wire's 63
/// bytes are refused, each alone; the batch goes on.
#[test]
fn fifo_oversized_input_and_long_name_are_refused_alone() {
    let t = tempfile::tempdir().unwrap();
    let (objects, _) = demo_objects_in(t.path());
    let fifo = objects.join("pipe.obj");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let long = format!("{}.obj", "n".repeat(70));
    std::fs::write(objects.join(&long), cube_obj(0.1)).unwrap();
    let store = t.path().join("store");
    let out = build(&store, &objects, &[]);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "{e}");
    if made {
        assert!(
            e.contains("pipe.obj") && e.contains("not a regular file"),
            "{e}"
        );
    } else {
        eprintln!("SKIPPED the FIFO part: mkfifo failed");
    }
    assert!(e.contains("longer than the 63"), "{e}");
    assert_eq!(
        object_names(&list_json(&store)),
        vec!["demo_bottle", "demo_box", "demo_mug"]
    );
    // Over the size limit (1 MiB here; the demo box is a few KiB, the limit is checked
    // before reading).
    let big = t.path().join("big");
    std::fs::create_dir_all(&big).unwrap();
    let mut text = cube_obj(0.1);
    while text.len() < 2 << 20 {
        text.push_str("# padding padding padding padding padding padding padding\n");
    }
    std::fs::write(big.join("big.obj"), text).unwrap();
    let out = build(&store, &big, &["--max-input-mib", "1"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("input size limit"),
        "{}",
        stderr(&out)
    );
}

/// A hand that cannot be meshed (no bodies) fails the build with exit 1 and leaves the store
/// as it was (it used to be committed in place of the good hand, failing every later build).
#[test]
fn unmeshable_hand_fails_the_build_and_leaves_the_store_as_it_was() {
    let t = tempfile::tempdir().unwrap();
    let (objects, store) = built_demo_store(t.path());
    let before = snapshot(&store);
    let sah = std::fs::read_to_string(repo_file("data/hands/sah.toml")).unwrap();
    let mut bodiless = String::new();
    let mut skip = 0;
    for line in sah.lines() {
        if line.starts_with("[[links.bodies]]") {
            skip = 3;
            continue;
        }
        if skip > 0 {
            skip -= 1;
            continue;
        }
        bodiless.push_str(line);
        bodiless.push('\n');
    }
    let hand = t.path().join("bodiless.toml");
    std::fs::write(&hand, bodiless).unwrap();
    let out = build_command_with_hand(&store, &objects, &hand, &[])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    // It named the hand inside the file ("--hand sah: ..."), not the file that was given.
    let err = stderr(&out);
    let want = format!(
        "{}: no preshape of this hand can be meshed (",
        hand.display()
    );
    assert!(err.contains(&want), "{err}");
    assert!(!err.contains("--hand sah"), "{err}");
    assert_eq!(snapshot(&store), before);
    assert_eq!(
        graspdb_store::Store::current_generation_id(&store).unwrap(),
        Some(1)
    );
    // And the next build with the good hand works.
    assert!(build(&store, &objects, &[]).status.success());
}

/// `--samples 0` and `--timeout-ms 0` are refused as flags (clap's usage error, exit 2).
#[test]
fn zero_samples_and_zero_timeout_are_refused_as_flags() {
    let t = tempfile::tempdir().unwrap();
    let s = t.path().join("s");
    let s = s.to_str().unwrap();
    let build = [
        "build",
        "--store",
        s,
        "--objects",
        "x.obj",
        "--samples",
        "0",
    ];
    let query = [
        "query",
        "--store",
        s,
        "--object",
        "x",
        "--via-service",
        "--timeout-ms",
        "0",
    ];
    for (args, flag) in [(&build[..], "--samples"), (&query[..], "--timeout-ms")] {
        assert_exit_naming(&run(args), 2, &[flag]);
    }
}

/// The demo box with two separate 4.4 m × 4.4 m × 1 cm slabs beside it, as OBJ: under the
/// 5 m size limit and describable (the box's patches), but its surface at the 2 mm contact
/// spacing is ~7·10⁷ points (~4 GiB), twice the default 2 GiB budget.
fn box_and_slab_obj() -> String {
    let mut s = String::from_utf8(demo_object_bytes("demo_box.obj")).unwrap();
    let mut first = s.lines().filter(|l| l.starts_with("v ")).count() + 1;
    s.push('\n');
    let (x0, w, t) = (0.2, 4.4, 0.01);
    for z0 in [0.0, 0.5] {
        push_box_obj(&mut s, [x0, 0.0, z0], [w, w, t], first);
        first += 8;
    }
    s
}

/// An object whose surface points are over the memory budget fails alone in a batch, named,
/// with the fix (`--unit`, `--longest-side`); the other objects are built; peak RSS stays
/// under 2 GiB (the points are counted, not made).
#[test]
fn object_over_the_surface_point_budget_fails_alone_in_a_batch() {
    let t = tempfile::tempdir().unwrap();
    let (objects, _) = demo_objects_in(t.path());
    std::fs::write(objects.join("slab.obj"), box_and_slab_obj()).unwrap();
    let store = t.path().join("store");
    assert_one_failure_naming(
        &build(&store, &objects, &[]),
        &[
            "slab.obj",
            "over the memory budget",
            "surface points",
            "2048 MiB",
            "--longest-side",
            "--unit mm",
        ],
    );
    assert_eq!(
        object_names(&list_json(&store)),
        vec!["demo_bottle", "demo_box", "demo_mug"]
    );
    assert_children_peak_rss_under_2_gib();
}

/// A hand whose mesh is over the budget fails the build (exit 1) before anything is computed
/// or committed, naming the hand, the grid and `hand_mesh.grid_spacing`; the store is as it
/// was. (The SAH's mesh is estimated at about 0.6 GiB, so a 256 MiB budget refuses it.)
#[test]
fn hand_over_the_mesh_budget_fails_the_build_and_leaves_the_store() {
    let t = tempfile::tempdir().unwrap();
    let (objects, store) = built_demo_store(t.path());
    let before = snapshot(&store);
    assert_exit_naming(
        &build(&store, &objects, &["--max-memory-mib", "256"]),
        1,
        &[
            "sah",
            "over the memory budget",
            "hand mesh",
            "hand_mesh.grid_spacing",
            "nothing was published",
        ],
    );
    assert_eq!(snapshot(&store), before);
}

/// `plan` with contacts that make the wrench hull too big, or with 4·10⁹ palm samples (224 GB
/// of poses), is a clear exit-1 error naming the file and the fix, before any of it is
/// allocated; `inspect` of a mesh over the budget's clean-up estimate likewise.
#[test]
fn plan_and_inspect_over_budget_exit_1_naming_the_file() {
    let t = tempfile::tempdir().unwrap();
    let (objects, _) = demo_objects_in(t.path());
    let mesh = objects.join("demo_box.obj");
    let mesh = mesh.to_str().unwrap();
    let quick = ["--samples", SAMPLES];
    let hull = [
        &quick[..],
        &["--contacts-per-link", "100000", "--cone-edges", "1024"],
    ]
    .concat();
    let palm = [&quick[..], &["--palm-samples", "4000000000"]].concat();
    let cases: [(Output, &[&str]); 3] = [
        (
            plan(mesh, "sah", PRESHAPE, &hull),
            &[
                "demo_box.obj",
                "wrench hull",
                "fewer contacts",
                "--cone-edges",
            ],
        ),
        (
            plan(mesh, "sah", PRESHAPE, &palm),
            &["demo_box.obj", "palm neighbourhood", "fewer --palm-samples"],
        ),
        (
            run(&[
                "inspect",
                "--mesh",
                mesh,
                "--vertex",
                "0",
                "--max-memory-mib",
                "1",
            ]),
            &[
                "demo_box.obj",
                "over the memory budget",
                "simplify the mesh",
            ],
        ),
    ];
    for (out, parts) in &cases {
        assert_exit_naming(out, 1, parts);
    }
    assert_children_peak_rss_under_2_gib();
}
