//! The debris of a process SIGKILLed inside iceoryx2's service creation must not hang anyone.
//!
//! iceoryx2 0.10 publishes a service's static config, then creates its dynamic config segment
//! (`shm_open`, then `ftruncate`). A creator killed between the two leaves an empty segment.
//! Opening it retries every millisecond without bound (`posix_shared_memory::open_impl` skips
//! its timeout on `MappingSizeIsZero`; as root the segment's write-only permission does not
//! stop the open, so that is the branch taken), and a node made with iceoryx2's default config
//! opens it when it cleans up the dead creator: connecting hangs forever.
//!
//! The test makes exactly that debris in a private iceoryx2 namespace (its own
//! `global.prefix`, so other tests' services are neither seen nor touched): a child process
//! creates an event service and is SIGKILLed, then the test empties the service's dynamic
//! config segment and gives it the creation permissions (owner write only), as a kill between
//! the two calls leaves it. It checks that a default node does hang on it (as root; that proves
//! the debris is the real thing), that `service::node_with` returns within its bound and
//! removes the debris, that the server's `Cleaner` then reclaims the dead node, and that the
//! service can be opened again.
//!
//! The child roles are tests of this binary that do nothing unless their environment variable
//! is set (the test re-runs its own executable for them).

use graspdb_client::service::{self, Cleaner, ABANDONED_AFTER};
use iceoryx2::prelude::*;
use std::io::{BufRead, BufReader};
use std::os::unix::fs::PermissionsExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const CREATOR: &str = "GRASPDB_TEST_HALF_CREATED_CREATOR";
const DEFAULT_NODE: &str = "GRASPDB_TEST_HALF_CREATED_DEFAULT_NODE";
const SERVICE: &str = "graspdb/test/half-created";

fn private_config(prefix: &str) -> Config {
    let mut c = Config::global_config().clone();
    c.global.prefix = FileName::new(prefix.as_bytes()).unwrap();
    c
}

fn event_service(node: &Node<ipc::Service>) -> Result<(), String> {
    node.service_builder(&SERVICE.try_into().unwrap())
        .event()
        .open_or_create()
        .map(|_| ())
        .map_err(|e| format!("{e:?}"))
}

/// When this process plays the child role whose namespace is in `$env`: a node in that
/// namespace (with iceoryx2's default cleanup).
fn role_node(env: &str) -> Option<Node<ipc::Service>> {
    let prefix = std::env::var(env).ok()?;
    let node = NodeBuilder::new()
        .config(&private_config(&prefix))
        .create::<ipc::Service>()
        .unwrap();
    Some(node)
}

/// Child role: creates the service in the namespace `$CREATOR`, says so, waits to be killed.
#[test]
fn role_creator() {
    let Some(node) = role_node(CREATOR) else {
        return;
    };
    let _svc = node
        .service_builder(&SERVICE.try_into().unwrap())
        .event()
        .open_or_create()
        .unwrap();
    println!("graspdb-ready");
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// Child role: makes a node with iceoryx2's default cleanup in the namespace `$DEFAULT_NODE`.
#[test]
fn role_default_node() {
    let Some(_node) = role_node(DEFAULT_NODE) else {
        return;
    };
    println!("graspdb-created");
}

fn role(name: &str, env: &str, prefix: &str) -> Child {
    Command::new(std::env::current_exe().unwrap())
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(env, prefix)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits up to `within` for a line `want` on the child's stdout.
fn says(child: &mut Child, want: &str, within: Duration) -> bool {
    let out = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let want = want.to_string();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines() {
            match line {
                Ok(l) if l.contains(want.as_str()) => {
                    let _ = tx.send(());
                    return;
                }
                Ok(_) => {}
                Err(_) => return,
            }
        }
    });
    rx.recv_timeout(within).is_ok()
}

fn kill(mut child: Child) {
    let _ = child.kill();
    let _ = child.wait();
}

/// The segments of the namespace in /dev/shm.
fn segments(prefix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir("/dev/shm")
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}

/// Runs `f` on a thread; `None` if it has not returned within `within` (the thread is left).
fn within<T: Send + 'static>(
    within: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> Option<T> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(within).ok()
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc_geteuid() == 0 }
}

extern "C" {
    #[link_name = "geteuid"]
    fn libc_geteuid() -> u32;
}

/// Removes every file of the private namespace (in /dev/shm and under iceoryx2's root
/// directory) when dropped, and the node directories that held only such files.
struct Namespace(String);

impl Drop for Namespace {
    fn drop(&mut self) {
        fn sweep(dir: &std::path::Path, prefix: &str) -> bool {
            let Ok(entries) = std::fs::read_dir(dir) else {
                return false;
            };
            let mut removed = false;
            for e in entries.flatten() {
                let p = e.path();
                if e.file_type().is_ok_and(|t| t.is_dir()) {
                    if sweep(&p, prefix)
                        && std::fs::read_dir(&p).is_ok_and(|mut d| d.next().is_none())
                    {
                        let _ = std::fs::remove_dir(&p);
                    }
                } else if e.file_name().to_string_lossy().starts_with(prefix) {
                    removed |= std::fs::remove_file(&p).is_ok();
                }
            }
            removed
        }
        sweep(std::path::Path::new("/dev/shm"), &self.0);
        let root = Config::global_config().global.root_path().to_string();
        sweep(std::path::Path::new(&root), &self.0);
    }
}

#[test]
fn a_service_half_created_by_a_killed_process_hangs_no_node() {
    if !std::path::Path::new("/dev/shm").is_dir() {
        eprintln!("skipped: no /dev/shm (POSIX shared memory is elsewhere on this system)");
        return;
    }
    let prefix = format!("iox2t{}_", std::process::id());
    let _namespace = Namespace(prefix.clone());
    let config = private_config(&prefix);

    // A creator, SIGKILLed after creating the service.
    let mut creator = role("role_creator", CREATOR, &prefix);
    assert!(
        says(&mut creator, "graspdb-ready", Duration::from_secs(20)),
        "the creator did not create the service"
    );
    kill(creator);
    let dynamic: Vec<PathBuf> = segments(&prefix)
        .into_iter()
        .filter(|p| p.to_string_lossy().ends_with(".dynamic"))
        .collect();
    assert_eq!(dynamic.len(), 1, "one dynamic config segment: {dynamic:?}");
    // What a kill between shm_open and ftruncate leaves: empty, owner-write only.
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&dynamic[0])
        .unwrap();
    f.set_len(0).unwrap();
    drop(f);
    std::fs::set_permissions(&dynamic[0], std::fs::Permissions::from_mode(0o200)).unwrap();
    let emptied = Instant::now();

    // iceoryx2's default node creation cleans up the dead creator and hangs on the debris.
    if is_root() {
        let mut default = role("role_default_node", DEFAULT_NODE, &prefix);
        let created = says(&mut default, "graspdb-created", Duration::from_secs(3));
        kill(default);
        assert!(
            !created,
            "a default node was created despite the debris: the reproduction no longer \
             reproduces iceoryx2's unbounded wait (a newer iceoryx2?), so revisit service::config"
        );
    } else {
        eprintln!(
            "not root: the open of a write-only segment is refused, so iceoryx2's hang (a root \
             peer's) is not shown; the bounded path is still checked"
        );
    }

    // graspdb's node: returns within its bound, and the debris is gone.
    let cfg = config.clone();
    let node = within(ABANDONED_AFTER + Duration::from_secs(10), move || {
        service::node_with(&cfg).map_err(|e| e.to_string())
    })
    .expect("service::node_with hung on the half-created service")
    .unwrap();
    assert!(
        emptied.elapsed() >= ABANDONED_AFTER,
        "the debris is removed only once it is older than ABANDONED_AFTER"
    );
    assert!(
        !dynamic[0].exists(),
        "the empty segment was not removed: {}",
        dynamic[0].display()
    );
    drop(node);

    // The server's cleaner reclaims the dead creator (and with it the half-created service),
    // within its bound.
    let cfg = config.clone();
    let report = within(Duration::from_secs(20), move || {
        let c = Cleaner::spawn(&cfg).map_err(|e| e.to_string())?;
        Ok::<_, String>(c.cleanup_within(Duration::from_secs(5)))
    })
    .expect("the cleaner hung")
    .unwrap()
    .expect("the cleanup did not finish within its bound");
    assert!(
        report.cleanups >= 1,
        "the dead creator was not reclaimed: {report:?}"
    );

    // Now even a default node is made at once, and the service opens again.
    let cfg = config.clone();
    let reopened = within(Duration::from_secs(10), move || {
        let node = NodeBuilder::new()
            .config(&cfg)
            .create::<ipc::Service>()
            .map_err(|e| format!("{e:?}"))?;
        event_service(&node)
    })
    .expect("a default node hung after the cleanup");
    reopened.unwrap();
}
