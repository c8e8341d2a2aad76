//! What a user sees when the input is bad, found by running the CLI on bad inputs: each test is
//! a message that was wrong (said something false, named nothing, said a thing twice) or a bad
//! input that went through without a word, and asserts the message that replaced it and that
//! nothing was written.

use crate::common::cli::{run, stderr, stdout};
use crate::common::realbuild::{build, built_demo_store, list_json};
use std::path::Path;

/// Stderr of `graspdb ARGS`, after asserting that it exited with `code` and did not panic.
fn refused(args: &[&str], code: i32) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err
}

/// A URDF of a box palm and a two-link finger, each link's shape inside `<TAG>` (`collision`
/// or `visual`) as `tags` gives them, link by link.
fn urdf(tags: [&str; 3]) -> String {
    let shapes = [
        r#"<box size="0.08 0.02 0.08"/>"#,
        r#"<cylinder radius="0.01" length="0.05"/>"#,
        r#"<sphere radius="0.01"/>"#,
    ];
    let mut s = String::from("<robot name=\"t\">\n");
    for ((name, shape), tag) in ["base", "f1", "f2"].iter().zip(shapes).zip(tags) {
        s.push_str(&format!(
            "  <link name=\"{name}\"><{tag}><geometry>{shape}</geometry></{tag}></link>\n"
        ));
    }
    s.push_str(
        r#"  <joint name="j1" type="revolute"><parent link="base"/><child link="f1"/><origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5"/></joint>
  <joint name="j2" type="revolute"><parent link="f1"/><child link="f2"/><origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="0" upper="1.5"/></joint>
</robot>
"#,
    );
    s
}

fn hand_import(dir: &Path, urdf_text: &str, overlay: Option<&str>) -> (std::process::Output, bool) {
    let u = dir.join("t.urdf");
    std::fs::write(&u, urdf_text).unwrap();
    let out = dir.join("t.toml");
    let mut args = vec![
        "hand-import".to_string(),
        "--urdf".into(),
        u.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    if let Some(text) = overlay {
        let o = dir.join("t.overlay.toml");
        std::fs::write(&o, text).unwrap();
        args.extend(["--overlay".into(), o.display().to_string()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    (run(&args), out.exists())
}

/// A URDF whose links have only `<visual>` geometry used to import "successfully" into a hand
/// of no bodies at all, without a word (only `<collision>` is fitted).
#[test]
fn hand_import_of_a_urdf_without_collision_geometry_is_refused_naming_the_file() {
    let t = tempfile::tempdir().unwrap();
    let (o, written) = hand_import(t.path(), &urdf(["visual"; 3]), None);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!written, "no hand file is written");
    assert!(
        err.contains("t.urdf: none of the 3 links has collision geometry"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// A link with `<visual>` but no `<collision>` gets no bodies: the import says so.
#[test]
fn hand_import_notes_each_link_that_has_only_visual_geometry() {
    let t = tempfile::tempdir().unwrap();
    let (o, written) = hand_import(t.path(), &urdf(["collision", "visual", "collision"]), None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(written);
    let out = stdout(&o);
    assert!(
        out.contains("note: link \"f1\" (line 3) has <visual> but no <collision> geometry: it gets no bodies"),
        "{out}"
    );
    assert!(
        !out.contains("link \"f2\" (line"),
        "f2 has collision geometry: {out}"
    );
}

/// Overlay errors about names used to read "overlay overlay: palm ..." (the file's name was
/// the literal "overlay") and did not list the names the hand has.
#[test]
fn hand_import_overlay_errors_name_the_overlay_file_and_the_valid_names() {
    let t = tempfile::tempdir().unwrap();
    let good = urdf(["collision"; 3]);
    let (o, written) = hand_import(t.path(), &good, Some("palm = \"nope\"\n"));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!written);
    assert!(!err.contains("overlay overlay"), "{err}");
    assert!(
        err.contains(
            "t.overlay.toml: palm \"nope\" is not a link of the hand (links: base, f1, f2)"
        ),
        "{err}"
    );
    let (o, _) = hand_import(
        t.path(),
        &good,
        Some("[[couplings]]\njoint = \"jx\"\nleader = \"j1\"\n"),
    );
    let err = stderr(&o);
    assert!(
        err.contains(
            "t.overlay.toml: couplings: joint \"jx\" is not a joint of the hand (joints: j1, j2)"
        ),
        "{err}"
    );
}

/// A fitting error (a zero radius) named the link but not the description it is in.
#[test]
fn hand_import_fit_errors_name_the_description_file() {
    let t = tempfile::tempdir().unwrap();
    let text = urdf(["collision"; 3]).replace(r#"radius="0.01" length"#, r#"radius="0" length"#);
    let (o, written) = hand_import(t.path(), &text, None);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!written);
    assert!(
        err.contains("t.urdf: link \"f1\": collision part 0: radius 0"),
        "{err}"
    );
}

/// An OBJ file of vertices and no face was reported as "no vertices and no faces" (tobj drops
/// vertices that no face uses before the clean-up sees them).
#[test]
fn obj_with_vertices_but_no_faces_is_not_called_vertexless() {
    let t = tempfile::tempdir().unwrap();
    let vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // A two-corner face is no face either.
    for (name, text) in [
        ("v.obj", vertices.to_string()),
        ("seg.obj", format!("{vertices}f 1 2\n")),
    ] {
        let mesh = t.path().join(name).display().to_string();
        std::fs::write(&mesh, text).unwrap();
        let err = refused(&["inspect", "--mesh", &mesh, "--vertex", "0"], 1);
        let want = format!("{name}: empty mesh: no faces (the file has 3 vertices");
        assert!(err.contains(&want) && !err.contains("no vertices"), "{err}");
    }
}

/// `verify` printed "CURRENT: CURRENT is missing": the problem names CURRENT itself.
#[test]
fn verify_says_current_is_missing_once() {
    let t = tempfile::tempdir().unwrap();
    let (_, store) = built_demo_store(t.path());
    std::fs::remove_file(store.join("CURRENT")).unwrap();
    let o = run(&["verify", "--store", store.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let out = stdout(&o);
    assert_eq!(out.lines().next(), Some("CURRENT is missing"), "{out}");
    assert!(!out.contains("CURRENT: CURRENT"), "{out}");
    std::fs::write(store.join("CURRENT"), "garbage\n").unwrap();
    let out = stdout(&run(&["verify", "--store", store.to_str().unwrap()]));
    let first = out.lines().next().unwrap_or_default();
    assert!(first.starts_with("bad store pointer "), "{out}");
    assert!(first.contains("/CURRENT: "), "{out}");
}

/// `render -k 0` and `export -k 0` showed one grasp; `render --supersample 0` rendered as 1.
/// Both are refused now, before anything is read or written.
#[test]
fn render_and_export_refuse_zero_top_and_zero_supersampling() {
    let t = tempfile::tempdir().unwrap();
    let store = t.path().join("no-store").display().to_string();
    for (cmd, file, flag) in [
        ("render", "r.png", "-k"),
        ("export", "e.glb", "-k"),
        ("render", "r.png", "--supersample"),
    ] {
        let out = t.path().join(file);
        let o = out.display().to_string();
        let err = refused(
            &[
                cmd, "--store", &store, "--object", "x", "--out", &o, flag, "0",
            ],
            2,
        );
        assert!(err.contains("invalid value '0'"), "{err}");
        assert!(!out.exists(), "{cmd} {flag} 0 wrote {o}");
    }
}

/// `query --min-epsilon nan` filtered nothing and said nothing (every comparison with NaN is
/// false). It is refused, before the store is opened.
#[test]
fn query_refuses_a_nan_min_epsilon() {
    let err = refused(
        &[
            "query",
            "--store",
            "no-store",
            "--object",
            "x",
            "--min-epsilon",
            "nan",
        ],
        1,
    );
    assert!(err.contains("--min-epsilon: not a number (NaN)"), "{err}");
}

/// `quality --help` said "--contacts: JSON array of contacts", so users passed the array and
/// got "cannot read [...]: No such file or directory". The help says FILE now, and so does
/// the error when the argument looks like the JSON itself.
#[test]
fn quality_contacts_given_inline_says_it_takes_a_file() {
    let err = refused(
        &[
            "quality",
            "--contacts",
            r#"[{"point":[0,0,0],"normal":[0,0,1]}]"#,
        ],
        1,
    );
    assert!(
        err.contains("--contacts takes a file, not the JSON"),
        "{err}"
    );
    let help = stdout(&run(&["quality", "--help"]));
    assert!(help.contains("--contacts <FILE>"), "{help}");
    assert!(help.contains("A JSON file"), "{help}");
}

/// A hand whose bodies span kilometres made `hand-mesh` say "grid of 18446744073709551615
/// points" (a saturated count) without naming the hand.
#[test]
fn hand_mesh_of_a_huge_hand_names_the_hand_and_its_extent() {
    let t = tempfile::tempdir().unwrap();
    let sah = std::fs::read_to_string(crate::common::realbuild::repo_file("data/hands/sah.toml"))
        .unwrap();
    let first = sah.find("semi_axes = [").expect("sah.toml has semi-axes");
    let end = first + sah[first..].find(']').unwrap() + 1;
    let huge = format!(
        "{}semi_axes = [1000000.0, 0.01, 0.01]{}",
        &sah[..first],
        &sah[end..]
    );
    let hand = t.path().join("huge.toml");
    std::fs::write(&hand, huge).unwrap();
    let out = t.path().join("h.ply");
    let (h, o) = (hand.display().to_string(), out.display().to_string());
    let args = [
        "hand-mesh",
        "--hand",
        &h,
        "--preshape",
        "paper_closed",
        "--out",
        &o,
    ];
    let err = refused(&args, 1);
    assert!(!err.contains("18446744073709551615"), "{err}");
    // The palm's box is rotated, so its extent along an axis is a little under 2e6 m.
    let want = "huge.toml, preshape paper_closed: the hand's bodies span 1.99";
    assert!(err.contains(want), "{err}");
    assert!(err.contains("e6 m along one axis"), "{err}");
    assert!(!out.exists());
}

/// The object records of `store` by name (`list --json`'s objects).
fn stored_objects(store: &Path) -> Vec<serde_json::Value> {
    let mut objects = list_json(store)["objects"].as_array().unwrap().clone();
    for o in &mut objects {
        // Build timings differ between builds of the same records.
        o.as_object_mut().unwrap().remove("timings");
    }
    objects
}

/// A bad `objects.toml` (a misspelt key, a bad value) was reported, and then the objects it
/// meant to scale were built with the default options anyway, replacing their stored
/// records (a mm mesh would be built as metres); a bad value was printed as `Some(-1.0)`, and
/// an entry for a misspelt object name was ignored without a word. Now the objects a bad
/// manifest covers are left as stored, and a name no input has is reported with the close
/// ones.
#[test]
fn build_with_a_bad_manifest_keeps_the_stored_objects_instead_of_building_them_unscaled() {
    let t = tempfile::tempdir().unwrap();
    let (objects, store) = built_demo_store(t.path());
    // Stored at scale 0.5, so that a build with the default options would change the record.
    let manifest = objects.join("objects.toml");
    std::fs::write(&manifest, "[objects.demo_box]\nscale = 0.5\n").unwrap();
    assert!(build(&store, &objects, &[]).status.success());
    let before = stored_objects(&store);
    let scales: Vec<_> = before
        .iter()
        .map(|o| (&o["name"], &o["object_scale"]))
        .collect();
    assert!(
        scales.contains(&(&"demo_box".into(), &0.5.into())),
        "{scales:?}"
    );
    for (text, want) in [
        (
            "[objects.demo_box]\nscael = 0.001\n",
            "bad manifest (the objects in its folder: not built until the manifest is fixed; stored records are kept): TOML parse error",
        ),
        (
            "[objects.demo_box]\nscale = -1\n",
            "objects.demo_box.scale = -1: must be a positive number (demo_box not built",
        ),
    ] {
        std::fs::write(&manifest, text).unwrap();
        let o = build(&store, &objects, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{text}: {err}");
        assert!(err.contains(want) && !err.contains("Some("), "{text}: {err}");
        assert_eq!(stored_objects(&store), before, "{text}: the stored objects changed");
    }
    std::fs::write(&manifest, "[objects.demo_bx]\nscale = 0.5\n").unwrap();
    let o = build(&store, &objects, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let want =
        "objects.toml: objects.demo_bx: no input object has this name (did you mean: demo_box)";
    assert!(err.contains(want), "{err}");
}

/// A truncated binary PLY and a manifest with a misspelt key made multi-line failure reasons
/// (ply-rs's tab-indented cause chain, TOML's quoted source), breaking `build`'s one line per
/// failed input. Each is one line now, still naming the file and what is wrong.
#[test]
fn build_failure_reasons_are_one_line() {
    let t = tempfile::tempdir().unwrap();
    let objects = t.path().join("objects");
    std::fs::create_dir_all(&objects).unwrap();
    let mut ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    ply.extend((0..9).flat_map(|i| (i as f32).to_le_bytes()));
    ply.extend([3, 0, 0, 0, 0]);
    std::fs::write(objects.join("cut.ply"), ply).unwrap();
    // In a folder of its own, so that it holds back nothing that is built here.
    let sub = objects.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::write(sub.join("objects.toml"), "[objects.cut]\nscael = 1\n").unwrap();
    let o = build(&t.path().join("store"), &objects, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let failed: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("graspdb build: "))
        .collect();
    assert_eq!(failed.len(), 2, "one line per failed input: {err}");
    let want = "objects.toml: bad manifest (the objects in its folder: not built until the manifest is fixed; stored records are kept): TOML parse error at line 2, column 1: unknown field `scael`";
    assert!(failed.iter().any(|l| l.contains(want)), "{err}");
    let want = "cut.ply: truncated PLY file: face data: ";
    assert!(failed.iter().any(|l| l.contains(want)), "{err}");
    // An ascii line ply-rs quotes is quoted whole, without the newline it ended in.
    let bad = objects.join("bad.ply");
    let header = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::fs::write(
        &bad,
        format!("{header}0 0 0\n1 0 0\n0 1 0\n3 0 1 2 extra\n"),
    )
    .unwrap();
    let err = refused(
        &["inspect", "--mesh", bad.to_str().unwrap(), "--vertex", "0"],
        1,
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("'3 0 1 2 extra'"), "{err}");
    assert!(!err.contains('\t'), "{err}");
}

/// A mesh file a description names but that cannot be read was reported as "missing.stl:
/// cannot read: ..." alone: which description, which line, was left to guess.
#[test]
fn hand_import_of_a_missing_mesh_names_the_description_line() {
    let t = tempfile::tempdir().unwrap();
    let text = urdf(["collision"; 3]).replace(
        r#"<sphere radius="0.01"/>"#,
        r#"<mesh filename="missing.stl"/>"#,
    );
    let (o, written) = hand_import(t.path(), &text, None);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!written);
    assert!(err.contains("t.urdf:4: <mesh>: "), "{err}");
    assert!(err.contains("missing.stl: cannot read"), "{err}");
}

/// MJCF: the `<include>` refusal stopped mid-sentence ("pass the file it includes into"), and
/// a plane or hfield geom was dropped without a word.
#[test]
fn hand_import_mjcf_include_refusal_is_a_whole_sentence_and_ground_geoms_are_noted() {
    let t = tempfile::tempdir().unwrap();
    let body = r#"<worldbody><body name="palm"><geom type="box" size="0.04 0.01 0.04"/><geom type="plane" size="1 1 1"/>
      <body name="f1" pos="0 0 0.05"><joint name="j1" type="hinge" axis="1 0 0" range="0 80"/><geom type="capsule" size="0.01 0.02"/></body>
    </body></worldbody>"#;
    let (m, out) = (t.path().join("m.xml"), t.path().join("m.toml"));
    let (m_s, out_s) = (m.display().to_string(), out.display().to_string());
    let args = ["hand-import", "--mjcf", &m_s, "--out", &out_s];
    std::fs::write(
        &m,
        format!("<mujoco model=\"m\"><include file=\"parts.xml\"/>{body}</mujoco>"),
    )
    .unwrap();
    let err = refused(&args, 1);
    let want = "m.xml:1: <include>: <include file=\"parts.xml\"> is not supported: paste that file's content here in its place";
    assert!(err.contains(want), "{err}");
    assert!(!out.exists());
    std::fs::write(&m, format!("<mujoco model=\"m\">\n{body}</mujoco>")).unwrap();
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("note: plane geom (line 2) not fitted: it is a ground shape"),
        "{text}"
    );
}

/// `build --hand BAD.toml` said the file twice: "--hand BAD.toml: BAD.toml: links[1] ...".
#[test]
fn build_with_an_invalid_hand_file_names_it_once() {
    let t = tempfile::tempdir().unwrap();
    let sah = std::fs::read_to_string(crate::common::realbuild::repo_file("data/hands/sah.toml"))
        .unwrap();
    let hand = t.path().join("bad.toml");
    std::fs::write(
        &hand,
        sah.replacen("semi_axes = [0.0599,", "semi_axes = [0.0,", 1),
    )
    .unwrap();
    let (objects, _) = crate::common::realbuild::demo_objects_in(t.path());
    let (h, o, s) = (
        hand.display().to_string(),
        objects.display().to_string(),
        t.path().join("store").display().to_string(),
    );
    let err = refused(&["build", "--store", &s, "--objects", &o, "--hand", &h], 1);
    assert_eq!(err.matches("bad.toml").count(), 1, "{err}");
    assert!(err.contains("every semi-axis must be > 0"), "{err}");
}

/// `--hand robot.urdf` parsed the URDF as TOML ("key with no value, expected `=`"); it says
/// what the file is and how to make a hand file of it.
#[test]
fn hand_given_a_robot_description_says_to_import_it() {
    let t = tempfile::tempdir().unwrap();
    let u = t.path().join("robot.urdf");
    std::fs::write(&u, urdf(["collision"; 3])).unwrap();
    let (u, out) = (u.display().to_string(), t.path().join("h.ply"));
    let o = out.display().to_string();
    let err = refused(
        &["hand-mesh", "--hand", &u, "--preshape", "open", "--out", &o],
        1,
    );
    let want = format!("a robot description, not a hand file (TOML): make one with `graspdb hand-import --urdf {u} --out HAND.toml`");
    assert!(err.contains(&want), "{err}");
    assert!(!out.exists());
}

/// `hand-mesh --out F`, `inspect --distances F`, `export --out F` and `render --out F` wrote F
/// in place, so a run that failed or was killed half way left a half-written F (or a good
/// earlier F cut short). They write a sibling and rename it.
#[test]
fn killed_while_writing_leaves_the_earlier_out_file_whole() {
    let t = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_graspdb");
    let mesh = crate::common::realbuild::repo_file("data/objects/demo_box.obj");
    let mug = crate::common::realbuild::repo_file("data/objects/demo_mug.ply");
    let mug_only = format!("--mesh {} --mesh-only --out", mug.display());
    for (file, args) in [
        ("m.glb", &*format!("export {mug_only}")),
        ("m.ply", &*format!("export {mug_only}")),
        ("m.png", &*format!("render {mug_only}")),
        (
            "h.ply",
            "hand-mesh --hand sah --preshape paper_closed --out",
        ),
        (
            "d.txt",
            &*format!("inspect --mesh {} --vertex 0 --distances", mesh.display()),
        ),
    ] {
        let out = t.path().join(file);
        std::fs::write(&out, "an earlier output\n").unwrap();
        // A file-size limit far below the output's size: the write fails (SIGXFSZ) half way.
        let script = format!("ulimit -f 16; exec {bin} {args} {}", out.display());
        let status = std::process::Command::new("sh")
            .args(["-c", &script])
            .status()
            .unwrap();
        assert!(!status.success(), "{args}");
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text, "an earlier output\n", "{args}");
    }
}

/// A hand file with a TOML syntax error or an unknown key was reported with the `toml` crate's
/// quoted snippet, over five lines (and the file's name in the middle of the first). Every
/// command that takes `--hand` says it on one line that names the file, line and column.
#[test]
fn hand_file_toml_errors_are_one_line_naming_file_line_and_column() {
    let t = tempfile::tempdir().unwrap();
    let sah = std::fs::read_to_string(crate::common::realbuild::repo_file("data/hands/sah.toml"))
        .unwrap();
    let root = "root = \"palm\"\n";
    let line = sah[..sah.find(root).unwrap()].lines().count() + 1;
    let cases = [
        (
            "syntax.toml",
            sah.replacen(root, "root = palm\n", 1),
            format!("syntax.toml: TOML parse error at line {line}, column 8: "),
        ),
        (
            "unknown.toml",
            sah.replacen(root, &format!("{root}colour = \"red\"\n"), 1),
            format!(
                "unknown.toml: TOML parse error at line {}, column 1: unknown field `colour`",
                line + 1
            ),
        ),
    ];
    let mesh = crate::common::realbuild::repo_file("data/objects/demo_box.obj");
    let (mesh, store) = (
        mesh.display().to_string(),
        t.path().join("store").display().to_string(),
    );
    let out = t.path().join("h.ply").display().to_string();
    for (name, text, want) in cases {
        let hand = t.path().join(name);
        std::fs::write(&hand, text).unwrap();
        let h = hand.display().to_string();
        let p = "paper_closed";
        for args in [
            vec!["build", "--store", &store, "--objects", &mesh, "--hand", &h],
            vec!["plan", "--mesh", &mesh, "--hand", &h, "--preshape", p],
            vec!["match", "--mesh", &mesh, "--hand", &h, "--preshape", p],
            vec!["hand-mesh", "--hand", &h, "--preshape", p, "--out", &out],
        ] {
            let err = refused(&args, 1);
            assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
            assert!(err.contains(&want), "{args:?}: {err}");
            assert_eq!(err.matches(name).count(), 1, "{args:?}: {err}");
        }
    }
}

/// A hand-import overlay with a TOML syntax error or an unknown key: the same one line, naming
/// the overlay, line and column, and no hand file written.
#[test]
fn hand_import_overlay_toml_errors_are_one_line_naming_file_line_and_column() {
    let t = tempfile::tempdir().unwrap();
    let good = urdf(["collision"; 3]);
    for (overlay, want) in [
        (
            "palm = \"base\"\nfingers = [\n",
            "t.overlay.toml: TOML parse error at line 2, column 12: unclosed array",
        ),
        (
            "palm = \"base\"\n  colour = 1\n",
            "t.overlay.toml: TOML parse error at line 2, column 3: unknown field `colour`",
        ),
    ] {
        let (o, written) = hand_import(t.path(), &good, Some(overlay));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(!written, "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(want), "{err}");
    }
}

/// `match` warned "FILE: vertex 8: no geodesic circle could be traced around vertex 8 (...)"
/// for each sample it could not describe: the vertex twice. Here the samples on a 1 mm speck
/// beside a box, which no 30 mm circle fits on.
#[test]
fn match_warning_about_an_undescribed_patch_names_the_vertex_once() {
    let t = tempfile::tempdir().unwrap();
    let mut obj = String::new();
    for [x, y, z] in [0, 1]
        .iter()
        .flat_map(|&z| [[0, 0, z], [1, 0, z], [1, 1, z], [0, 1, z]])
    {
        obj.push_str(&format!(
            "v {} {} {}\n",
            0.2 * x as f64,
            0.2 * y as f64,
            0.2 * z as f64
        ));
    }
    for [x, y, z] in [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]] {
        obj.push_str(&format!(
            "v {} {} {}\n",
            0.5 + 0.001 * x as f64,
            0.5 + 0.001 * y as f64,
            0.5 + 0.001 * z as f64
        ));
    }
    // The box's six sides, then the speck's four, all outward.
    obj.push_str(
        "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n\
         f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\nf 9 11 10\nf 9 10 12\nf 9 12 11\nf 10 11 12\n",
    );
    let mesh = t.path().join("speck.obj");
    std::fs::write(&mesh, obj).unwrap();
    let m = mesh.display().to_string();
    let args = [
        "match",
        "--mesh",
        &m,
        "--hand",
        "sah",
        "--preshape",
        "paper_closed",
        "--samples",
        "12",
    ];
    let o = run(&args);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("WARN")).collect();
    assert_eq!(warnings.len(), 4, "one per speck vertex: {err}");
    let mut vertices = Vec::new();
    for w in warnings {
        let want =
            "speck.obj: patch not described: no geodesic circle could be traced around vertex ";
        let at = w.find(want).unwrap_or_else(|| panic!("{w}")) + want.len();
        let n: String = w[at..].chars().take_while(char::is_ascii_digit).collect();
        assert_eq!(w.matches(&format!("vertex {n}")).count(), 1, "{w}");
        vertices.push(n.parse::<u32>().unwrap());
    }
    vertices.sort();
    assert_eq!(vertices, [8, 9, 10, 11], "{err}");
    assert!(err.contains("(4 not describable)"), "{err}");
}
