//! The store under faults, with the real `graspdb` binary on stores it builds: a byte flipped
//! anywhere in the current generation, a deleted `CURRENT` or generation file, a read-only
//! mount, and a full disk. Each test states the guarantee of docs/design/store.md it proves.

use crate::common::json_close::Proc;
use crate::common::{cli, realbuild};
use realbuild::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// SplitMix64 (no rand dependency).
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn grasps_by_object(list: &serde_json::Value) -> BTreeMap<String, u64> {
    list["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["name"].as_str().unwrap().to_string(),
                o["grasps"].as_u64().unwrap(),
            )
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

fn current_file(store: &Path) -> PathBuf {
    let g = graspdb_store::Store::current_generation_id(store)
        .unwrap()
        .unwrap();
    graspdb_store::gen_file::file_path(store, g)
}

/// Two objects built into `store`; `generations` builds (the later ones of unchanged inputs,
/// so every generation holds the same records).
fn built_store(t: &Path, name: &str, generations: u32) -> (PathBuf, PathBuf) {
    let objects = t.join(format!("{name}-objects"));
    write_demo_objects(&objects, None);
    let store = t.join(name);
    for _ in 0..generations {
        let out = build(&store, &objects, &[]);
        assert!(out.status.success(), "build: {}", stderr(&out));
    }
    (store, objects)
}

/// Guarantee: a byte flipped anywhere in the current generation, then a build of one object,
/// never publishes a generation with fewer grasps for any object than before; the build either
/// repairs the store or is refused with a message naming the damage. 50 seeds, over a store
/// with one generation (nothing intact to fall back on) and one with two.
#[test]
fn byte_flip_then_one_object_build_never_loses_grasps() {
    let t = tempfile::tempdir().unwrap();
    let (one_gen, objects) = built_store(t.path(), "one", 1);
    let (two_gen, _) = built_store(t.path(), "two", 2);
    let before = grasps_by_object(&list_json(&one_gen));
    assert_eq!(before, grasps_by_object(&list_json(&two_gen)));
    assert!(before.values().sum::<u64>() > 0);
    // The one-object build: only the box (unchanged, so its units are skipped when intact).
    let single = t.path().join("single");
    std::fs::create_dir_all(&single).unwrap();
    std::fs::copy(objects.join("demo_box.obj"), single.join("demo_box.obj")).unwrap();

    let mut rng = 0x666c_6970_u64;
    let (mut repaired, mut refused) = (0, 0);
    for seed in 0..50u32 {
        let template = if seed % 2 == 0 { &one_gen } else { &two_gen };
        let store = t.path().join(format!("case-{seed}"));
        copy_dir(template, &store);
        let file = current_file(&store);
        let mut bytes = std::fs::read(&file).unwrap();
        let at = (next(&mut rng) % bytes.len() as u64) as usize;
        bytes[at] ^= (next(&mut rng) % 255 + 1) as u8;
        std::fs::write(&file, &bytes).unwrap();

        let out = build(&store, &single, &[]);
        if out.status.success() {
            let after = grasps_by_object(&list_json(&store));
            assert_eq!(after, before, "seed {seed} (byte {at}): {}", stderr(&out));
            repaired += 1;
        } else {
            let e = stderr(&out);
            assert_eq!(out.status.code(), Some(1), "seed {seed} (byte {at}): {e}");
            assert!(e.contains("damaged"), "seed {seed} (byte {at}): {e}");
            assert!(!e.contains("panicked"), "seed {seed}: {e}");
            assert_eq!(
                graspdb_store::Store::current_generation_id(&store).unwrap(),
                Some(1),
                "seed {seed}: refused, so nothing was published"
            );
            // A build with every input repairs it.
            let out = build(&store, &objects, &[]);
            assert!(
                out.status.success(),
                "seed {seed}: full build: {}",
                stderr(&out)
            );
            assert_eq!(grasps_by_object(&list_json(&store)), before, "seed {seed}");
            refused += 1;
        }
        let v = cli::run(&["verify", "--store", store.to_str().unwrap()]);
        assert!(
            v.status.success(),
            "seed {seed}: verify after the build: {}",
            String::from_utf8_lossy(&v.stdout)
        );
        std::fs::remove_dir_all(&store).unwrap();
    }
    eprintln!(
        "50 flips: {repaired} repaired by the one-object build, {refused} refused then repaired"
    );
}

/// Guarantee: deleting `CURRENT`, or the generation file it names, loses no intact
/// generation: readers serve the newest intact one and say so, and the next build keeps it.
#[test]
fn deleted_current_or_current_generation_falls_back_to_the_newest_intact() {
    let t = tempfile::tempdir().unwrap();
    let (store, objects) = built_store(t.path(), "s", 2);
    let want = grasps_by_object(&list_json(&store));
    let s = store.to_str().unwrap();

    std::fs::remove_file(store.join("CURRENT")).unwrap();
    let out = cli::run(&["list", "--store", s, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["generation"], 2);
    assert!(
        stderr(&out).contains("CURRENT is missing"),
        "{}",
        stderr(&out)
    );
    let out = cli::run(&["verify", "--store", s]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "verify reports the missing pointer"
    );

    std::fs::remove_file(graspdb_store::gen_file::file_path(&store, 2)).unwrap();
    let out = cli::run(&["list", "--store", s, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["generation"], 1);
    assert_eq!(grasps_by_object(&v), want);
    let q = query_json(&store, "demo_box");
    assert!(q.is_object() || q.is_array());

    // With CURRENT back but naming the deleted generation: the same.
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    std::fs::remove_file(current_file(&store)).unwrap();
    let out = cli::run(&["list", "--store", s, "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("has no file"), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["generation"], 1);
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(grasps_by_object(&list_json(&store)), want);
    assert!(cli::run(&["verify", "--store", s]).status.success());
}

/// Every file under `dir`: bytes and modification time.
pub(crate) fn file_states(dir: &Path) -> BTreeMap<PathBuf, (Vec<u8>, std::time::SystemTime)> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            if m.is_dir() {
                stack.push(e.path());
            } else {
                out.insert(
                    e.path().strip_prefix(dir).unwrap().to_path_buf(),
                    (std::fs::read(e.path()).unwrap(), m.modified().unwrap()),
                );
            }
        }
    }
    out
}

fn run(cmd: &str, args: &[&str]) -> Result<(), String> {
    let out = Command::new(cmd)
        .args(args)
        .output()
        .map_err(|e| e.to_string())?;
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
    }
}

/// Unmounts on drop.
struct Mount(PathBuf);
impl Drop for Mount {
    fn drop(&mut self) {
        let _ = run("umount", &[self.0.to_str().unwrap()]);
    }
}

/// The readers: list, query and serve (one request through the service), on `store`.
fn run_readers(store: &Path, service: &str) {
    let s = store.to_str().unwrap();
    let out = cli::run(&["list", "--store", s, "--json"]);
    assert!(out.status.success(), "list: {}", stderr(&out));
    query_json(store, "demo_box");
    let out = cli::run(&["verify", "--store", s]);
    assert!(
        out.status.success(),
        "verify: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let server = Command::new(env!("CARGO_BIN_EXE_graspdb"))
        .args([
            "serve",
            "--store",
            s,
            "--service",
            service,
            "--wait",
            "hybrid",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut server = Proc(server);
    let start = std::time::Instant::now();
    loop {
        let out = cli::run(&[
            "query",
            "--store",
            s,
            "--object",
            "demo_box",
            "--via-service",
            "--service",
            service,
            "--timeout-ms",
            "500",
            "--json",
        ]);
        if out.status.success() {
            break;
        }
        assert!(
            server.0.try_wait().unwrap().is_none(),
            "serve exited: {}",
            stderr(&out)
        );
        assert!(
            start.elapsed().as_secs() < 60,
            "the server never answered: {}",
            stderr(&out)
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

/// Guarantee: readers never write. `list`, `query`, `verify` and `serve` leave every file's
/// bytes and mtime unchanged, and they work on a read-only bind mount of the store.
#[test]
fn readers_change_no_file_and_work_on_a_read_only_mount() {
    let t = tempfile::tempdir().unwrap();
    let (store, _) = built_store(t.path(), "s", 1);
    let states = file_states(&store);
    let service = format!("graspdb-ro-{}", std::process::id());
    run_readers(&store, &service);
    assert_eq!(file_states(&store), states, "readers changed a file");

    let mnt = t.path().join("ro");
    std::fs::create_dir_all(&mnt).unwrap();
    let (s, m) = (store.to_str().unwrap(), mnt.to_str().unwrap());
    if let Err(e) = run("mount", &["--bind", s, m]) {
        eprintln!("SKIPPED the read-only mount part: `mount --bind` is not permitted here ({e})");
        return;
    }
    let _guard = Mount(mnt.clone());
    if let Err(e) = run("mount", &["-o", "remount,ro,bind", m]) {
        eprintln!("SKIPPED the read-only mount part: remount read-only failed ({e})");
        return;
    }
    assert!(
        std::fs::write(mnt.join("probe"), b"x").is_err(),
        "the mount is not read-only"
    );
    run_readers(&mnt, &format!("{service}-ro"));
    drop(_guard);
    assert_eq!(file_states(&store), states, "readers changed a file");
}

/// Guarantee: a full disk fails the build with one clear message and changes nothing readers
/// see; once space is freed, a build succeeds. On a 20 MiB tmpfs.
#[test]
fn full_disk_fails_the_build_and_the_store_works_after_space_is_freed() {
    let t = tempfile::tempdir().unwrap();
    let mnt = t.path().join("tmpfs");
    std::fs::create_dir_all(&mnt).unwrap();
    let m = mnt.to_str().unwrap();
    if let Err(e) = run("mount", &["-t", "tmpfs", "-o", "size=20m", "tmpfs", m]) {
        eprintln!("SKIPPED: mounting a tmpfs is not permitted here ({e})");
        return;
    }
    let _guard = Mount(mnt.clone());
    let objects = t.path().join("objects");
    write_demo_objects(&objects, Some(1));
    let store = mnt.join("store");
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "first build: {}", stderr(&out));
    let before = snapshot(&store);

    // Fill the disk.
    let filler = mnt.join("filler");
    {
        use std::io::Write;
        let mut f = std::fs::File::create(&filler).unwrap();
        let chunk = vec![0xa5u8; 64 * 1024];
        while f.write_all(&chunk).and_then(|_| f.sync_all()).is_ok() {}
    }
    // A build with changed inputs must write, and fails with one clear message.
    write_demo_objects(&objects, Some(2));
    let out = build(&store, &objects, &[]);
    let e = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{e}");
    assert!(e.contains("no space left"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(e.matches("error").count(), 1, "one message: {e}");
    assert_eq!(snapshot(&store), before, "readers see the last generation");

    std::fs::remove_file(&filler).unwrap();
    let out = build(&store, &objects, &[]);
    assert!(
        out.status.success(),
        "after freeing space: {}",
        stderr(&out)
    );
    assert!(cli::run(&["verify", "--store", store.to_str().unwrap()])
        .status
        .success());
}

/// Guarantee: one server per service. A second `serve` on a live service name is refused,
/// naming the store the first serves; a store deleted and built again (generation 1 again, a
/// new store identity) is reloaded by the running server.
#[test]
fn second_serve_is_refused_and_a_recreated_store_is_reloaded() {
    let t = tempfile::tempdir().unwrap();
    let (store, objects) = built_store(t.path(), "served", 1);
    let (other, _) = built_store(t.path(), "other", 1);
    let service = format!("graspdb-owner-{}", std::process::id());
    let log = t.path().join("serve.log");
    let first = Command::new(env!("CARGO_BIN_EXE_graspdb"))
        .args(["--log", "graspdb_query=info", "serve", "--store"])
        .arg(&store)
        .args(["--service", &service, "--wait", "hybrid", "--poll-ms", "50"])
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let _first = Proc(first);
    let wait_for = |what: &str| {
        let start = std::time::Instant::now();
        loop {
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            if text.contains(what) {
                return text;
            }
            assert!(
                start.elapsed().as_secs() < 60,
                "never logged {what:?}: {text}"
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    };
    wait_for("grasps of generation 1");

    let out = Command::new(env!("CARGO_BIN_EXE_graspdb"))
        .args(["serve", "--store"])
        .arg(&other)
        .args(["--service", &service])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("already served"), "{e}");
    assert!(
        e.contains(&store.canonicalize().unwrap().display().to_string()),
        "names the store served: {e}"
    );

    // Recreated: deleted and built again, so it is at generation 1 again.
    let before = wait_for("grasps of generation 1")
        .matches("serving a new index")
        .count();
    std::fs::remove_dir_all(&store).unwrap();
    let out = build(&store, &objects, &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    let start = std::time::Instant::now();
    loop {
        let text = std::fs::read_to_string(&log).unwrap();
        if text.matches("serving a new index").count() > before {
            break;
        }
        assert!(
            start.elapsed().as_secs() < 60,
            "the recreated store was never reloaded: {text}"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}
