//! Crash safety of the build driver and the store: SIGKILL a build process at random moments,
//! at least 20 times; after every kill the current generation (if any) opens, verifies and is
//! complete; afterwards a build finishes and equals a clean build of the same inputs.
//!
//! The killed process is this test binary re-executed as a child (`kill9_child` below) running
//! the real driver and store with the small counting stages, so the kill lands inside real
//! sled writes, flushes and pointer switches. `tests/it/build_kill9.rs` at the workspace root does
//! the same against the real `graspdb build` binary and geometry.

use crate::build_common::*;
use graspdb_app::build::run_build;
use graspdb_store::Store;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

const ENV_STORE: &str = "GRASPDB_KILL9_STORE";
const ENV_OBJECTS: &str = "GRASPDB_KILL9_OBJECTS";
const ENV_HAND: &str = "GRASPDB_KILL9_HAND";
const OBJECTS: usize = 6;

fn stages() -> CountingStages {
    CountingStages {
        plan_sleep_ms: 8,
        ..Default::default()
    }
}

/// The child: runs one build when the parent set the environment, else does nothing.
#[test]
fn kill9_child() {
    let (Some(store), Some(objects), Some(hand)) = (
        std::env::var_os(ENV_STORE),
        std::env::var_os(ENV_OBJECTS),
        std::env::var_os(ENV_HAND),
    ) else {
        return;
    };
    let o = options(Path::new(&store), Path::new(&objects), Path::new(&hand));
    run_build(&o, &stages()).unwrap();
}

/// Every object has its record, mesh and descriptors, and both preshapes' results.
fn assert_complete(store: &Path) {
    let s = Store::open_all(store).unwrap();
    s.verify().unwrap();
    s.metadata().unwrap();
    let objects = s.objects().unwrap();
    assert_eq!(objects.len(), OBJECTS, "generation {}", s.generation());
    for o in objects {
        let d = s.object_patches(&o.name).unwrap();
        assert_eq!(d.len(), o.descriptors as usize);
        assert!(s.object_mesh(&o.name).unwrap().is_some());
        let sets = s.grasp_sets(&o.name, "toy").unwrap();
        assert_eq!(sets.len(), 2, "{} has both preshapes", o.name);
        for set in sets {
            assert_eq!(set.grasps.len(), d.len());
            assert_eq!(
                s.placements(&o.name, "toy", &set.preshape).unwrap().len(),
                d.len()
            );
        }
    }
}

/// A small deterministic generator (no rand dependency): SplitMix64.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[test]
fn sigkill_at_random_moments_never_breaks_the_store() {
    let t = tempfile::tempdir().unwrap();
    let (objects, hand) = fixture(t.path(), OBJECTS);
    let store = t.path().join("store");
    let exe = std::env::current_exe().unwrap();
    let mut rng = 0x5EED_u64;
    let (mut killed, mut finished) = (0, 0);
    let mut generations = std::collections::BTreeSet::new();
    // Rounds until 24 kills have landed (a child that finished first is not a kill).
    for round in 0..80u32 {
        if killed >= 24 {
            break;
        }
        // Change one object every round so every run has real work to be killed in.
        std::fs::write(
            objects.join(format!("obj{}.off", round as usize % OBJECTS)),
            tetra_off(0.05 + 0.001 * f64::from(round), 0.0),
        )
        .unwrap();
        let mut child = Command::new(&exe)
            .args([
                "build_kill9::kill9_child",
                "--exact",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(ENV_STORE, &store)
            .env(ENV_OBJECTS, &objects)
            .env(ENV_HAND, &hand)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(next(&mut rng) % 120));
        // Every 8th round runs to the end, so that later kills land on top of complete
        // generations even when a loaded machine makes every child slower than the window
        // (the test failed with "generations seen: {}" under load 10 before this).
        if round % 8 == 7 {
            child.wait().unwrap();
        }
        // Child::kill sends SIGKILL on Unix.
        match child.try_wait().unwrap() {
            Some(_) => finished += 1,
            None => {
                child.kill().unwrap();
                killed += 1;
            }
        }
        child.wait().unwrap();
        if let Some(g) = Store::current_generation_id(&store).unwrap_or(None) {
            assert_complete(&store);
            generations.insert(g);
        }
    }
    assert!(
        killed >= 20,
        "only {killed} kills landed ({finished} finished first)"
    );
    // Some kills must land after a commit, so that complete generations were checked.
    assert!(generations.len() >= 2, "generations seen: {generations:?}");
    eprintln!("{killed} killed, {finished} finished, generations seen {generations:?}");
    // The next build finishes, and equals a clean build of the same inputs.
    run_build(&options(&store, &objects, &hand), &stages()).unwrap();
    assert_complete(&store);
    let clean = t.path().join("clean");
    run_build(&options(&clean, &objects, &hand), &stages()).unwrap();
    assert_eq!(
        Store::open_all(&store).unwrap().content().unwrap(),
        Store::open_all(&clean).unwrap().content().unwrap()
    );
    let leftovers = graspdb_store::generation::list_generations(&store).unwrap();
    assert!(leftovers.len() <= 2, "pruned: {leftovers:?}");
}
