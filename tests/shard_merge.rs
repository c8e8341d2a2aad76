//! `graspdb build --shard 0/2` and `--shard 1/2`, then `graspdb merge`, equals a single build
//! of the same inputs (real binary, real stages): the same `list --json` (counts, hands,
//! failed, parameters) and the same `query --json` for every object.

#[path = "common/realbuild.rs"]
mod realbuild;
use realbuild::*;

#[test]
fn two_shards_merged_equal_a_single_build() {
    let t = tempfile::tempdir().unwrap();
    let objects = t.path().join("objects");
    let mut names = write_demo_objects(&objects, None);
    // A third object (the demo mug) so both shards are likely to own something.
    std::fs::copy(
        repo_file("data/objects/demo_mug.ply"),
        objects.join("demo_mug.ply"),
    )
    .unwrap();
    names.push("demo_mug".into());
    names.sort();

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
    let out = graspdb(&[
        "merge",
        "--into",
        merged.to_str().unwrap(),
        shard_dirs[0].to_str().unwrap(),
        shard_dirs[1].to_str().unwrap(),
    ]);
    assert!(out.status.success(), "merge: {}", stderr(&out));
    let (m, s) = (snapshot(&merged), snapshot(&single));
    assert_eq!(object_names(&m.list), names);
    assert!(total_grasps(&s.list) > 0);
    assert_eq!(m, s);
}
