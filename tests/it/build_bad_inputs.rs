//! `graspdb build` on a folder of broken meshes beside good ones (real binary, real stages):
//! the good ones are built; each broken one is reported with its file and reason, on stderr and
//! in `list --json`'s `failed`; and the exit status is 3 ("some inputs failed", documented in
//! `graspdb build --help`; 2 is clap's usage error).

use crate::common::realbuild;
use realbuild::*;

/// (file name, bytes, words one of which the reason must contain).
fn broken_inputs() -> Vec<(&'static str, Vec<u8>, &'static [&'static str])> {
    // Binary STL whose header claims 10^9 triangles but holds one.
    let mut huge_stl = vec![0u8; 80];
    huge_stl.extend_from_slice(&1_000_000_000u32.to_le_bytes());
    huge_stl.extend_from_slice(&[0u8; 50]);
    // Seeded garbage (xorshift), not starting with "ply".
    let mut x = 0x9E37_79B9u32;
    let garbage: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x >> 24) as u8
        })
        .collect();
    vec![
        ("empty.off", Vec::new(), &["empty", "truncated"]),
        (
            "truncated.off",
            b"OFF\n8 12 0\n0 0 0\n1 0 0\n0 1 0\n".to_vec(),
            &["truncated", "can hold at most"],
        ),
        (
            "nan.obj",
            b"v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n".to_vec(),
            &["non-finite"],
        ),
        (
            "index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 9\n".to_vec(),
            &["out of range"],
        ),
        (
            "huge_header.off",
            b"OFF\n1000000000 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(),
            &["claims"],
        ),
        ("huge_count.stl", huge_stl, &["claims"]),
        ("garbage.ply", garbage, &["malformed", "truncated"]),
    ]
}

#[test]
fn broken_meshes_are_reported_and_good_ones_built_with_exit_status_3() {
    let t = tempfile::tempdir().unwrap();
    let (objects, good) = demo_objects_in(t.path());
    let broken = broken_inputs();
    for (name, bytes, _) in &broken {
        std::fs::write(objects.join(name), bytes).unwrap();
    }
    let store = t.path().join("store");
    let out = build(&store, &objects, &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(3), "exit status; stderr:\n{err}");

    // The good ones are built and served.
    let list = list_json(&store);
    assert_eq!(object_names(&list), good);
    assert!(total_grasps(&list) > 0, "{list}");
    for n in &good {
        query_json(&store, n);
    }

    // Each broken one: on stderr with its file and reason, and in `failed` likewise.
    let failed = list["failed"].as_array().unwrap();
    assert_eq!(failed.len(), broken.len(), "{failed:?}");
    for (name, _, words) in &broken {
        let path = objects.join(name).display().to_string();
        let f = failed
            .iter()
            .find(|f| f["file"] == path.as_str())
            .unwrap_or_else(|| panic!("{name} not in failed: {failed:?}"));
        let reason = f["reason"].as_str().unwrap();
        assert!(
            words.iter().any(|w| reason.contains(w)),
            "{name}: reason {reason:?} lacks {words:?}"
        );
        let line = format!("failed: {path}: {reason}");
        assert!(err.contains(&line), "stderr lacks {line:?}:\n{err}");
        // The file is named once: the reason does not repeat it.
        assert!(
            !reason.contains(*name),
            "{name}: reason {reason:?} repeats the file"
        );
        assert!(!err.contains("backtrace"), "{err}");
    }
}

#[test]
fn exit_statuses_are_documented_in_build_help() {
    let out = run(&["build", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("Exit status"), "{help}");
    assert!(help.contains("3  some inputs failed"), "{help}");
    // And a usage error is not mistaken for it.
    let out = run(&["build", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2));
}
