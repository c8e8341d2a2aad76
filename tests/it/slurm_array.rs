//! The catalogue build on a real Slurm: a single-node cluster (Debian's `slurm-wlm` and
//! `munge`, config generated on the loopback by `deploy/slurm/local-cluster.sh`) runs
//! `deploy/slurm/submit.sh 3` — the job array `build-array.sbatch` over `data/objects` with 3
//! shards and the dependent `merge.sbatch` — and the merged store must equal a single-machine
//! build of the same inputs (`list --json` and `query --json` of every object).
//!
//! Opt-in: it runs only with `GRASPDB_SLURM_TEST=1` (as root, with slurm-wlm and munge
//! installed; `.ci/run` sets the flag and `scripts/setup.sh` installs them), and is skipped with
//! a printed reason otherwise. Bounded: the jobs get [`JOB_TIMEOUT`], and the daemons are
//! stopped (by their pid files) when the test ends, whatever the outcome.
//!
//! A host whose Slurm can run no batch script at all is not a failure of the scripts here: the
//! cluster lives under cargo's target tmp dir (where the test binaries themselves run, so not
//! on a noexec mount), and a trivial `--wrap` job runs first. If the spool cannot run programs
//! or that job fails with `execve(): ... Permission denied` (seen once in CI, with the cluster
//! under /tmp), the test prints why, with the mount and the logs, and skips.

use crate::common::realbuild;
use realbuild::*;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// How long the array and the merge may take together before the test fails.
const JOB_TIMEOUT: Duration = Duration::from_secs(600);
const SHARDS: usize = 3;

/// The cluster of one test, stopped on drop.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

/// `local-cluster.sh start`'s exit status when DIR cannot run programs.
const SPOOL_CANNOT_EXEC: i32 = 3;

impl Cluster {
    /// The started cluster, or `Err(reason)` when this host cannot run a batch script.
    fn start(dir: &Path) -> Result<Cluster, String> {
        let out = Command::new(repo_file("deploy/slurm/local-cluster.sh"))
            .arg("start")
            .arg(dir)
            .output()
            .unwrap();
        let cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
        };
        if out.status.code() == Some(SPOOL_CANNOT_EXEC) {
            return Err(stderr(&out).trim().to_string());
        }
        assert!(
            out.status.success(),
            "local-cluster.sh start: {}{}",
            String::from_utf8_lossy(&out.stdout),
            stderr(&out)
        );
        Ok(cluster)
    }

    /// Runs a job of no project code (`--wrap=true`) and waits for it: `Err(reason)` when the
    /// host's Slurm cannot exec its batch script, a panic on any other failure.
    fn probe(&self, jobs: &Path) -> Result<(), String> {
        let out_file = jobs.join("probe.out");
        let out = self
            .command("timeout")
            .arg("120")
            .arg("sbatch")
            .args(["--wait", "--parsable", "--job-name=probe", "--wrap=true"])
            .arg(format!("--chdir={}", jobs.display()))
            .arg(format!("--output={}", out_file.display()))
            .output()
            .unwrap();
        if out.status.success() {
            return Ok(());
        }
        let job_text = std::fs::read_to_string(&out_file).unwrap_or_default();
        let why = format!(
            "sbatch --wrap=true: {}{}\n--- probe.out\n{job_text}\n--- spool mount: {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            stderr(&out),
            spool_mount(&self.dir.join("spool")),
            self.logs()
        );
        if job_text.contains("execve()") && job_text.contains("Permission denied") {
            Err(why)
        } else {
            panic!("a trivial Slurm job failed: {why}");
        }
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// The job's state from `scontrol` (`COMPLETED`, `FAILED`, ...), `None` once forgotten.
    fn job_states(&self, job: &str) -> Vec<String> {
        let out = self
            .command("scontrol")
            .args(["show", "job", "-o", job])
            .output()
            .unwrap();
        String::from_utf8_lossy(&out.stdout)
            .split_whitespace()
            .filter_map(|f| f.strip_prefix("JobState="))
            .map(str::to_string)
            .collect()
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for f in ["slurmctld.log", "slurmd.log"] {
            let text = std::fs::read_to_string(self.dir.join("log").join(f)).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            s += &format!("--- {f}\n");
            for l in tail.into_iter().rev() {
                s += l;
                s.push('\n');
            }
        }
        s
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(repo_file("deploy/slurm/local-cluster.sh"))
            .arg("stop")
            .arg(&self.dir)
            .output();
    }
}

#[test]
fn slurm_array_of_three_shards_merged_equals_a_single_build() {
    if std::env::var("GRASPDB_SLURM_TEST").as_deref() != Ok("1") {
        eprintln!(
            "skipped: set GRASPDB_SLURM_TEST=1 to run the single-node Slurm test (.ci/run does)"
        );
        return;
    }
    let t = tempfile::tempdir_in(test_root()).unwrap();
    let jobs = t.path().join("jobs");
    std::fs::create_dir_all(&jobs).unwrap();
    let cluster = match Cluster::start(&t.path().join("slurm")) {
        Ok(c) => c,
        Err(why) => return skip_host(&why),
    };
    if let Err(why) = cluster.probe(&jobs) {
        return skip_host(&why);
    }

    let objects = repo_file("data/objects");
    let single = t.path().join("single");
    let out = build(&single, &objects, &[]);
    assert!(out.status.success(), "single build: {}", stderr(&out));
    let stores = t.path().join("stores");
    // The same build flags as `realbuild::build_command` (one task per core here).
    let out = cluster
        .command(repo_file("deploy/slurm/submit.sh").to_str().unwrap())
        .arg(SHARDS.to_string())
        .arg("--cpus-per-task=1")
        .arg(format!("--chdir={}", jobs.display()))
        .env("GRASPDB", env!("CARGO_BIN_EXE_graspdb"))
        .env("GRASPDB_OBJECTS", &objects)
        .env("GRASPDB_HAND", repo_file("data/hands/sah.toml"))
        .env("GRASPDB_STORES", &stores)
        .env(
            "GRASPDB_BUILD_ARGS",
            format!("--preshape {PRESHAPE} --samples {SAMPLES}"),
        )
        .output()
        .unwrap();
    assert!(out.status.success(), "submit.sh: {}", stderr(&out));
    let ids = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let (build_job, merge_job) = ids.split_once(' ').expect("submit.sh prints two job ids");

    let start = Instant::now();
    loop {
        let merge = cluster.job_states(merge_job);
        if merge.iter().any(|s| s == "COMPLETED") {
            break;
        }
        let failed = |states: &[String]| {
            states.iter().any(|s| {
                !matches!(
                    s.as_str(),
                    "PENDING" | "RUNNING" | "COMPLETED" | "COMPLETING"
                )
            })
        };
        let array = cluster.job_states(build_job);
        assert!(
            !failed(&merge) && !failed(&array),
            "jobs failed: array {array:?}, merge {merge:?}\n{}\n{}",
            job_outputs(&jobs),
            cluster.logs()
        );
        assert!(
            start.elapsed() < JOB_TIMEOUT,
            "jobs not done after {JOB_TIMEOUT:?}: array {array:?}, merge {merge:?}\n{}",
            cluster.logs()
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    // Every array task ran, as shard I of 3.
    let outputs = job_outputs(&jobs);
    for i in 0..SHARDS {
        assert!(
            stores.join(format!("shard-{i}")).is_dir(),
            "no store of shard {i}\n{outputs}"
        );
    }
    let merged = stores.join("grasps");
    let (m, s) = (snapshot(&merged), snapshot(&single));
    assert_eq!(object_names(&m.list).len(), 3, "{outputs}");
    assert!(total_grasps(&s.list) > 0);
    assert_eq!(m, s);
}

/// Where the test's files go: cargo's target tmp dir, unless its path is so long that the
/// cluster's Unix sockets (munged's, and slurmstepd's in the spool, `<host>_<job>.<step>`)
/// would pass the 108-byte `sun_path` limit; then the system temp dir.
fn test_root() -> PathBuf {
    let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let host_len =
        std::fs::read_to_string("/proc/sys/kernel/hostname").map_or(64, |h| h.trim().len());
    // "/.tmpXXXXXX/slurm/spool/" + host + "_4294967295.4294967295"
    if target.as_os_str().len() + 24 + host_len + 22 < 108 {
        target
    } else {
        std::env::temp_dir()
    }
}

fn skip_host(why: &str) {
    eprintln!("SKIPPED: this host's Slurm cannot run a batch script, so the job scripts cannot be tested here:\n{why}");
}

/// `findmnt`'s target and options for the filesystem holding `dir`.
fn spool_mount(dir: &Path) -> String {
    Command::new("findmnt")
        .args(["-no", "TARGET,OPTIONS", "-T"])
        .arg(dir)
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|e| format!("findmnt: {e}"))
}

/// Every job output file's text, for failure messages.
fn job_outputs(dir: &Path) -> String {
    let mut s = String::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut files: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files {
            s += &format!(
                "--- {}\n{}",
                f.display(),
                std::fs::read_to_string(&f).unwrap_or_default()
            );
        }
    }
    s
}
