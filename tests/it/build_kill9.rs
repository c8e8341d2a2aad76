//! Crash safety of the real `graspdb build` (real geometry stages, real sled store): SIGKILL it
//! at seeded random moments, at least 40 times. After every kill the current generation (when
//! there is one) opens and is complete: `list --json` works and names every object, and
//! `query --json` works for every listed object. Afterwards a build finishes, and its result
//! equals a clean build's: the same `list --json` (bar generation and timings), the same
//! `query --json` for every object, and the same store content (every key and payload byte).
//!
//! Each build is kept cheap rather than the test long: a round changes one of the two objects
//! (alternately), so a killed rebuild redoes one object's descriptors and planning.
//!
//! Every round toggles a trailing `#` comment in every input file, so each killed build has a
//! whole rebuild of both objects to be killed in (descriptors, planning, writes, commit); once
//! a build has finished, every other round runs with `--checkpoint-every 1`.

use crate::common::realbuild;
use realbuild::*;
use std::path::Path;
use std::time::{Duration, Instant};

/// SplitMix64: a small seeded generator (no rand dependency).
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The current generation, if any, is complete as a reader sees it.
fn assert_served_generation_complete(store: &Path, names: &[String], round: u32) {
    let published = graspdb_store::Store::current_generation_id(store)
        .unwrap()
        .is_some();
    if !published {
        let out = run(&["list", "--store", store.to_str().unwrap(), "--json"]);
        assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
        if !out.status.success() {
            // Killed before the first generation file was complete: nothing is served, and
            // readers say so cleanly.
            return;
        }
        // Killed after the first generation file was renamed into place but before CURRENT
        // named it: readers serve that complete generation and say CURRENT is missing
        // (docs/design/store.md; the next build writes CURRENT). This window is a few
        // microseconds wide; a CI run on 2026-12-21 hit it and the test, which expected a
        // refusal, failed.
        assert!(
            stderr(&out).contains("CURRENT is missing"),
            "round {round}: {}",
            stderr(&out)
        );
    }
    let list = list_json(store);
    assert_eq!(object_names(&list), names, "round {round}: {list}");
    assert_eq!(list["hands"][0]["name"], "sah");
    for n in names {
        let q = query_json(store, n);
        assert!(q.is_object() || q.is_array(), "round {round}: {q}");
    }
    // Without CURRENT the store is served but not intact: verify says so until a build.
    if published {
        let s = graspdb_store::Store::open_all(store).unwrap();
        s.verify().unwrap();
    }
}

/// Rewrites demo object `i` of [`DEMO_OBJECTS`] in `dir` followed by `# variant v` (the other
/// object is left as it is), so that a build redoes that object only.
fn change_one_object(dir: &Path, i: usize, v: u32) {
    let f = DEMO_OBJECTS[i % DEMO_OBJECTS.len()];
    // Regression: this read data/objects/{f}, and the demo mug is generated, not a file there.
    let mut bytes = demo_object_bytes(f);
    if !bytes.ends_with(b"\n") {
        bytes.push(b'\n');
    }
    bytes.extend_from_slice(format!("# variant {v}\n").as_bytes());
    std::fs::write(dir.join(f), bytes).unwrap();
}

#[test]
fn sigkill_of_real_build_at_random_moments_leaves_complete_generations() {
    let t = tempfile::tempdir().unwrap();
    let objects = t.path().join("objects");
    let names = write_demo_objects(&objects, Some(0));

    // A clean build of the final inputs (variant 0), and how long one build takes.
    let clean = t.path().join("clean");
    let t0 = Instant::now();
    let out = build(&clean, &objects, &[]);
    let clean_secs = t0.elapsed().as_secs_f64();
    assert!(out.status.success(), "clean build: {}", stderr(&out));
    let clean_snap = snapshot(&clean);
    assert!(
        total_grasps(&clean_snap.list) > 0,
        "the clean build found no grasps, so the comparison would be empty"
    );
    // A rebuild of one changed object (the hand patch and the other object reused) is what
    // later rounds do.
    let probe = t.path().join("probe");
    build(&probe, &objects, &[]);
    change_one_object(&objects, 0, 1);
    let t0 = Instant::now();
    assert!(build(&probe, &objects, &[]).status.success());
    let rebuild_secs = t0.elapsed().as_secs_f64();
    eprintln!("clean build {clean_secs:.2} s, rebuild of one changed object {rebuild_secs:.2} s");
    // Kill moments spread over the whole of a build, the commit included: a first build
    // (hand patch too) while nothing is committed, a rebuild of one object afterwards.
    let first_window_ms = ((clean_secs * 1200.0) as u64).max(50);
    let window_ms = ((rebuild_secs * 1200.0) as u64).max(50);

    let store = t.path().join("store");
    let mut rng = 0x6B69_6C6C_u64;
    let (mut killed, mut finished) = (0u32, 0u32);
    let mut kill_times = Vec::new();
    let mut generations = std::collections::BTreeSet::new();
    for round in 0..140u32 {
        if killed >= 44 {
            break;
        }
        // A new variant of one object each round, so every build has work to be killed in.
        change_one_object(&objects, round as usize, round + 2);
        // Once one build has finished (so every object is stored), every other round commits
        // a checkpoint after each object, so kills also land in and between checkpoints.
        let extra: &[&str] = if finished > 0 && round % 2 == 1 {
            &["--checkpoint-every", "1"]
        } else {
            &[]
        };
        let mut child = build_command(&store, &objects, extra)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Until a build has committed, every round also builds the hand patch.
        let committed = graspdb_store::Store::current_generation_id(&store)
            .unwrap_or(None)
            .is_some();
        let at = next(&mut rng)
            % if committed {
                window_ms
            } else {
                first_window_ms
            };
        std::thread::sleep(Duration::from_millis(at));
        // Every 6th round runs to the end, so later kills land on top of complete generations
        // however slow a loaded machine makes the child.
        if round % 6 == 5 {
            child.wait().unwrap();
        }
        match child.try_wait().unwrap() {
            Some(status) => {
                assert!(status.success(), "round {round}: build failed: {status}");
                finished += 1;
            }
            None => {
                // Child::kill is SIGKILL on Unix.
                child.kill().unwrap();
                killed += 1;
                kill_times.push(at);
            }
        }
        child.wait().unwrap();
        assert_served_generation_complete(&store, &names, round);
        if let Some(g) = graspdb_store::Store::current_generation_id(&store).unwrap() {
            generations.insert(g);
        }
    }
    eprintln!(
        "{killed} SIGKILLs at ms {kill_times:?} (windows {first_window_ms} / {window_ms} ms), {finished} builds \
         finished first, generations seen {generations:?}"
    );
    assert!(
        killed >= 40,
        "only {killed} kills landed ({finished} finished first)"
    );
    assert!(generations.len() >= 2, "generations seen: {generations:?}");

    // The next build finishes and equals the clean build.
    write_demo_objects(&objects, Some(0));
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "build after kills: {}", stderr(&out));
    assert_served_generation_complete(&store, &names, u32::MAX);
    assert_eq!(snapshot(&store), clean_snap);
    assert_eq!(
        graspdb_store::Store::open_all(&store)
            .unwrap()
            .content()
            .unwrap(),
        graspdb_store::Store::open_all(&clean)
            .unwrap()
            .content()
            .unwrap(),
        "store content (every key and payload) equals the clean build's"
    );
    // Directories of killed builds are cleaned up and old generations pruned (keep 2).
    let gens = graspdb_store::generation::list_generations(&store).unwrap();
    assert!(gens.len() <= 2, "generations left: {gens:?}");
    assert!(
        !graspdb_store::generation::work_dir(&store).exists(),
        "the working database of killed builds is removed"
    );
}
