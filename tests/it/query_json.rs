//! `graspdb query --json`: design.md's keys exactly, the stored `bodies` and contacts (moved to
//! the world frame by `--object-pose`, checked against hand-computed transforms), and
//! `--via-service` returning the same grasps as the direct query, contacts and bodies included.

use graspdb_schema::hand::HandModel;
use graspdb_schema::{BodyPose, Grasp, ObjectRecord};
use graspdb_schema::{Pose, StoredMesh};
use graspdb_store::StoreWriter;
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use crate::common::cli::json;

use crate::common::json_close;
use crate::common::served_store;
use graspdb_test_records as test_records;

const BIN: &str = env!("CARGO_BIN_EXE_graspdb");
const H: f64 = std::f64::consts::FRAC_1_SQRT_2;

fn hand() -> HandModel {
    test_records::duo_hand(&["open"])
}

/// The best grasp (stable, ε 0.2) has hand-checkable values; the others only vary.
fn grasps() -> Vec<Grasp> {
    let best = Grasp {
        pose: Pose {
            translation: [0.0, 0.0, 0.1],
            rotation: [0.0, 0.0, 0.0, 1.0],
        },
        joints: vec![0.3],
        contacts: vec![test_records::contact([0.01, 0.0, 0.0], [1.0, 0.0, 0.0], 1)],
        bodies: vec![
            BodyPose {
                link: 0,
                pose: Pose {
                    translation: [0.1, 0.0, 0.0],
                    rotation: [0.0, 0.0, 0.0, 1.0],
                },
                semi_axes: [0.03, 0.02, 0.01],
                exponents: [0.5, 0.8],
            },
            BodyPose {
                link: 1,
                pose: Pose {
                    translation: [0.0, 0.05, 0.0],
                    rotation: [H, 0.0, 0.0, H], // 90° about x
                },
                semi_axes: [0.01, 0.01, 0.02],
                exponents: [1.0, 1.0],
            },
        ],
        ..test_records::grasp("open", true, 0.2, 1.5)
    };
    let mut out = vec![];
    for i in 0..12 {
        let a = (i as f64 * 0.9).sin();
        let half = 0.5 * a;
        let mut g = best.clone();
        g.placement_rank = i + 1;
        g.pose.translation = [0.03 * a, 0.02, 0.1];
        g.pose.rotation = [half.sin(), 0.0, 0.0, half.cos()];
        g.joints = vec![0.5 * a];
        g.epsilon = 0.1 * a; // below the best one's 0.2
        g.stable = a > 0.0;
        g.contacts[0].point = [0.01, 0.01 * a, 0.0];
        g.bodies[0].pose.translation = [0.1, a * 0.01, 0.0];
        out.push(g);
    }
    out.insert(5, best); // not first in the store, so the ranking must find it
    out
}

fn write_store(dir: &Path) {
    let w = StoreWriter::begin(dir).unwrap();
    let h = hand();
    w.put_hand(&h).unwrap();
    w.put_object(
        &ObjectRecord {
            object_scale: 0.5,
            ..test_records::object_record("cube")
        },
        &StoredMesh::default(),
        &[],
    )
    .unwrap();
    w.put_results(
        &test_records::grasp_set("cube", "duo", "open", grasps()),
        &[],
    )
    .unwrap();
    w.commit(&test_records::metadata(&[("duo", &["open"])]))
        .unwrap();
}

fn query(store: &Path, extra: &[&str]) -> Value {
    let out = Command::new(BIN)
        .args(["query", "--store"])
        .arg(store)
        .args(["--object", "cube", "--json"])
        .args(extra)
        .output()
        .unwrap();
    json(&out)
}

fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    k.sort_unstable();
    k
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn assert_vec(v: &Value, want: &[f64], what: &str) {
    let got = vec_of(v);
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{what}: {got:?} vs {want:?}");
    }
}

/// Quaternions equal up to sign (q and −q are the same rotation).
fn assert_quat(v: &Value, want: [f64; 4], what: &str) {
    let got = vec_of(v);
    let dot: f64 = got.iter().zip(want).map(|(a, b)| a * b).sum();
    assert!(
        (dot.abs() - 1.0).abs() < 1e-12,
        "{what}: {got:?} vs {want:?}"
    );
}

#[test]
fn query_json_has_exactly_the_design_keys_and_the_stored_bodies() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let v = query(dir.path(), &["-k", "4"]);
    assert_eq!(
        keys(&v),
        [
            "frame_id",
            "generation",
            "grasps",
            "hand",
            "hand_base_link",
            "object",
            "object_scale",
            "store_id"
        ]
    );
    assert_eq!(v["object"], "cube");
    assert_eq!(
        v["frame_id"], "cube",
        "no object pose: poses are in the object frame"
    );
    assert_eq!(v["hand_base_link"], "palm");
    assert!(v["generation"].as_u64().unwrap() > 0);
    // The store's identity, as `list --json` and `verify --json` print it.
    let id = v["store_id"].as_str().unwrap();
    assert_eq!(id.len(), 36, "{id}");
    assert!(graspdb_store::StoreId::parse(id).is_some(), "{id}");
    assert_eq!(v["hand"], "duo");
    assert_eq!(v["object_scale"], 0.5);
    let grasps = v["grasps"].as_array().unwrap();
    assert_eq!(grasps.len(), 4);
    for g in grasps {
        assert_eq!(
            keys(g),
            [
                "approach",
                "bodies",
                "contacts",
                "dissimilarity",
                "epsilon",
                "grasp_id",
                "joints",
                "pose",
                "preshape",
                "rank",
                "stable"
            ]
        );
        assert_eq!(
            g["grasp_id"].as_u64().unwrap() >> 32,
            0,
            "one preshape: index 0"
        );
        assert_eq!(keys(&g["pose"]), ["rotation", "translation"]);
        assert_eq!(keys(&g["joints"]), ["j0"]);
        for c in g["contacts"].as_array().unwrap() {
            assert_eq!(keys(c), ["link", "normal", "point"]);
        }
        for b in g["bodies"].as_array().unwrap() {
            assert_eq!(keys(b), ["exponents", "link", "pose", "semi_axes"]);
        }
    }
    // The best grasp is the stored record, bodies as stored (object frame), not recomputed by
    // kinematics: the palm body is 0.1 m along x even though the hand model puts it at the
    // root, and its semi-axes are the stored ones, not the model's.
    let g = &grasps[0];
    assert_eq!(g["rank"], 0);
    assert_eq!(g["epsilon"], 0.2);
    assert_eq!(g["joints"]["j0"], 0.3);
    let b = &g["bodies"][0];
    assert_eq!(b["link"], "palm");
    assert_vec(&b["pose"]["translation"], &[0.1, 0.0, 0.0], "body 0");
    assert_vec(&b["semi_axes"], &[0.03, 0.02, 0.01], "semi-axes");
    assert_vec(&b["exponents"], &[0.5, 0.8], "exponents");
    assert_eq!(g["bodies"][1]["link"], "finger");
    assert_eq!(g["contacts"][0]["link"], "finger");
    assert_vec(&g["contacts"][0]["point"], &[0.01, 0.0, 0.0], "contact");
}

#[test]
fn object_pose_moves_the_grasp_contacts_and_bodies_into_the_world() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    // World ← object: 90° about z, then (1, 2, 3). Rz maps (x, y, z) to (−y, x, z).
    let v = query(
        dir.path(),
        &["-k", "4", "--object-pose", &format!("1,2,3,0,0,{H},{H}")],
    );
    assert_eq!(v["frame_id"], "world");
    let g = &v["grasps"][0];
    assert_eq!(g["epsilon"], 0.2);
    assert_vec(&g["pose"]["translation"], &[1.0, 2.0, 3.1], "grasp pose");
    assert_quat(&g["pose"]["rotation"], [0.0, 0.0, H, H], "grasp rotation");
    assert_vec(
        &g["contacts"][0]["point"],
        &[1.0, 2.01, 3.0],
        "contact point",
    );
    assert_vec(
        &g["contacts"][0]["normal"],
        &[0.0, 1.0, 0.0],
        "contact normal",
    );
    let b0 = &g["bodies"][0]["pose"];
    assert_vec(&b0["translation"], &[1.0, 2.1, 3.0], "body 0");
    assert_quat(&b0["rotation"], [0.0, 0.0, H, H], "body 0 rotation");
    // Rz(90°)·Rx(90°) = the quaternion (½, ½, ½, ½).
    let b1 = &g["bodies"][1]["pose"];
    assert_vec(&b1["translation"], &[0.95, 2.0, 3.0], "body 1");
    assert_quat(&b1["rotation"], [0.5, 0.5, 0.5, 0.5], "body 1 rotation");
    // Sizes do not move.
    assert_vec(
        &g["bodies"][0]["semi_axes"],
        &[0.03, 0.02, 0.01],
        "semi-axes",
    );
}

#[test]
fn via_service_json_equals_the_direct_json_with_contacts_and_bodies() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path());
    let service = format!("graspdb/test/{}/query_json", std::process::id());
    let _server = served_store::serve(dir.path(), &service, "hybrid");
    served_store::wait_ready_on(&mut served_store::client(&service, 2000), "cube");
    let args = [
        "-k",
        "6",
        "--stable-only",
        "--object-pose",
        "0.3,-0.2,0.5,0,0,0.3826834323650898,0.9238795325112867",
        "--approach",
        "0,0,-1",
        "--max-angle",
        "170",
    ];
    let direct = query(dir.path(), &args);
    let mut with_service = args.to_vec();
    with_service.extend(["--via-service", "--service", &service]);
    let via = query(dir.path(), &with_service);
    let n = direct["grasps"].as_array().unwrap().len();
    assert!(n >= 3, "the query selects only {n} grasps");
    // What was missing before: the service path had `"contacts": []`.
    for g in via["grasps"].as_array().unwrap() {
        assert!(!g["contacts"].as_array().unwrap().is_empty());
        assert_eq!(g["bodies"].as_array().unwrap().len(), 2);
    }
    json_close::assert_close(&direct, &via, "$");
    // Regression: every `--via-service` printed iceoryx2's "No config file was loaded" warning
    // on stderr (the log level was set only after the config had been read).
    let out = Command::new(BIN)
        .args(["query", "--store"])
        .arg(dir.path())
        .args(["--object", "cube", "--via-service", "--service", &service])
        .env_remove("IOX2_LOG_LEVEL")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && err.trim().is_empty(), "{err}");
}

/// Copies a store directory (its files only: `CURRENT` and the generation files), so that the
/// copy has the same store identity.
fn copy_store(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dest = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            std::fs::create_dir_all(&dest).unwrap();
            copy_store(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), &dest).unwrap();
        }
    }
}

/// `query --via-service --store OTHER` against a server of `served`, retried until it succeeds
/// or says `until` (before the server is up the client reports no server or not ready);
/// returns the last output.
fn via_service_of(served: &Path, other: &Path, tag: &str, until: &str) -> std::process::Output {
    let service = format!("graspdb/test/{}/query_json_{tag}", std::process::id());
    let _server = served_store::serve(served, &service, "hybrid");
    let start = Instant::now();
    loop {
        let out = Command::new(BIN)
            .args(["query", "--store"])
            .arg(other)
            .args([
                "--object",
                "cube",
                "--json",
                "--via-service",
                "--service",
                &service,
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        if out.status.success() || err.contains(until) || start.elapsed() > Duration::from_secs(20)
        {
            return out;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn via_service_refuses_to_join_records_of_another_generation() {
    let served = tempfile::tempdir().unwrap();
    write_store(served.path()); // generation 1
                                // The same store (a copy: same identity) one generation on: its grasp ids need not mean
                                // the same grasps.
    let other = tempfile::tempdir().unwrap();
    copy_store(served.path(), other.path());
    write_store(other.path()); // generation 2
    let out = via_service_of(served.path(), other.path(), "gen", "generation");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("generation 1") && err.contains("generation 2"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "printed grasps it could not join");
}

#[test]
fn via_service_refuses_a_foreign_store_at_the_same_generation() {
    // Two stores made apart, both at generation 1 with the same object: only their identities
    // differ, and the service's grasp ids name the served store's grasps.
    let served = tempfile::tempdir().unwrap();
    write_store(served.path());
    let other = tempfile::tempdir().unwrap();
    write_store(other.path());
    let id = |dir: &Path| {
        let out = Command::new(BIN)
            .args(["list", "--json", "--store"])
            .arg(dir)
            .output()
            .unwrap();
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        v["store_id"].as_str().unwrap().to_string()
    };
    let (served_id, other_id) = (id(served.path()), id(other.path()));
    assert_ne!(served_id, other_id);
    let out = via_service_of(served.path(), other.path(), "foreign", "another store");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("serves another store") && err.contains(&served_id) && err.contains(&other_id),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "printed grasps of another store");

    // Against its own store the same query is answered, and carries that store's identity.
    let out = via_service_of(served.path(), served.path(), "own", "another store");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["store_id"], served_id.as_str());
    assert_eq!(v["generation"], 1);
}
