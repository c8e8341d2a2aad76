//! `graspdb build --shard 0/2` and `--shard 1/2`, then `graspdb merge`, equals a single build
//! of the same inputs (real binary, real stages): the same `list --json` (counts, hands,
//! failed, parameters) and the same `query --json` for every object. Merge refuses missing,
//! duplicate and mismatched shards and a non-empty target.

use crate::common::realbuild;
use realbuild::*;

/// Runs `graspdb merge --into INTO ARGS…` to the end.
fn merge(into: &std::path::Path, args: &[&str]) -> std::process::Output {
    run(&[&["merge", "--into", into.to_str().unwrap()][..], args].concat())
}

#[test]
fn two_shards_merged_equal_a_single_build() {
    let t = tempfile::tempdir().unwrap();
    // Three objects (the demo set includes the mug) so both shards are likely to own
    // something.
    let (objects, names) = demo_objects_in(t.path());

    let single = t.path().join("single");
    let out = build(&single, &objects, &[]);
    assert!(out.status.success(), "single: {}", stderr(&out));
    let mut shard_objects = Vec::new();
    let mut shard_dirs = Vec::new();
    for i in 0..2 {
        let dir = t.path().join(format!("shard{i}"));
        let spec = format!("{i}/2");
        let out = build(&dir, &objects, &["--shard", &spec]);
        assert!(out.status.success(), "shard {spec}: {}", stderr(&out));
        shard_objects.extend(object_names(&list_json(&dir)));
        shard_dirs.push(dir);
    }
    // The shards partition the objects.
    shard_objects.sort();
    assert_eq!(shard_objects, names, "each object in exactly one shard");

    let merged = t.path().join("merged");
    let out = merge(
        &merged,
        &[
            shard_dirs[0].to_str().unwrap(),
            shard_dirs[1].to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "merge: {}", stderr(&out));
    let (m, s) = (snapshot(&merged), snapshot(&single));
    assert_eq!(object_names(&m.list), names);
    assert!(total_grasps(&s.list) > 0);
    assert_eq!(m, s);

    // What merge refuses, each with a message naming the problem; nothing is written.
    let refused = |args: &[&str], want: &str| {
        let into = t.path().join("refused");
        let out = merge(&into, args);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(want), "{args:?}: {}", stderr(&out));
        assert!(
            graspdb_store::Store::current_generation_id(&into).map_or(true, |g| g.is_none()),
            "{args:?}: something was published"
        );
    };
    let (s0, s1) = (
        shard_dirs[0].to_str().unwrap(),
        shard_dirs[1].to_str().unwrap(),
    );
    refused(&[s0], "1/2 missing");
    refused(&[s0, s0], "given twice");
    let copy = t.path().join("shard0-copy");
    copy_store(&shard_dirs[0], &copy);
    refused(&[s0, copy.to_str().unwrap()], "and so is");
    // A shard built with other parameters.
    let other = t.path().join("shard1-other");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_graspdb"))
        .arg("build")
        .arg("--store")
        .arg(&other)
        .arg("--objects")
        .arg(&objects)
        .arg("--hand")
        .arg(repo_file("data/hands/sah.toml"))
        .args(["--preshape", PRESHAPE, "--samples", "30", "--shard", "1/2"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    refused(&[s0, other.to_str().unwrap()], "other parameters");
    // A shard of another count.
    let three = t.path().join("shard-of-3");
    let out = build(&three, &objects, &["--shard", "1/3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    refused(&[s0, three.to_str().unwrap()], "one of 2");
    // Into a store that holds a generation: refused, its content kept.
    let before = snapshot(&single);
    let out = merge(&single, &[s0, s1]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("already holds a store"),
        "{}",
        stderr(&out)
    );
    assert_eq!(snapshot(&single), before);
    // --allow-partial merges and names what is missing.
    let partial = t.path().join("partial");
    let out = merge(&partial, &["--allow-partial", s0]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("missing"), "{}", stderr(&out));
    assert!(stderr(&out).contains('1'), "{}", stderr(&out));
}

fn copy_store(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to.join("generations")).unwrap();
    std::fs::copy(from.join("CURRENT"), to.join("CURRENT")).unwrap();
    for e in std::fs::read_dir(from.join("generations")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join("generations").join(e.file_name())).unwrap();
    }
}
