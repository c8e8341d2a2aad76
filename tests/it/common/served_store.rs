//! A served test store: deterministic grasps of the two-link `duo` hand written through the
//! store API, `graspdb serve` on it as a killed-on-drop child, and a client that waits until it
//! answers. Used by the tests that talk to a real server from Rust, Python, C and C++.

use super::json_close;
use graspdb_client::{ClientOptions, QueryClient};
use graspdb_schema::hand::HandModel;
use graspdb_schema::ipc::{self, QueryRequest, Status};
use graspdb_schema::{Contact, Grasp, ObjectRecord, Pose, StoredMesh};
use graspdb_store::StoreWriter;
use graspdb_test_records as test_records;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

pub const BIN: &str = env!("CARGO_BIN_EXE_graspdb");

pub fn unique_service(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "graspdb/test/{}/{tag}/{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// A two-link hand with one body per link and two preshapes.
pub fn hand() -> HandModel {
    test_records::duo_hand(&["open", "closed"])
}

/// Deterministic grasps with varied qualities and poses; `salt` changes every value.
pub fn grasps(object: usize, preshape: &str, n: usize, salt: f64) -> Vec<Grasp> {
    (0..n)
        .map(|i| {
            let a = (i as f64 * 0.7 + object as f64 + salt).sin();
            let b = (i as f64 * 1.3 + salt).cos();
            let half = 0.5 * (a * 3.0);
            Grasp {
                preshape: preshape.into(),
                placement_rank: i as u32,
                sample: i as u32,
                pose: Pose {
                    translation: [0.05 * a, 0.05 * b, 0.1],
                    rotation: [0.0, half.sin(), 0.0, half.cos()],
                },
                joints: vec![0.8 * b],
                dissimilarity: 1.0 + i as f64 * 0.25,
                epsilon: 0.05 * a,
                stable: a > 0.0,
                contacts: vec![
                    Contact {
                        point: [0.01, 0.0, 0.0],
                        normal: [1.0, 0.0, 0.0],
                        link: 1,
                    };
                    1 + i % 3
                ],
                bodies: vec![graspdb_schema::BodyPose {
                    link: 1,
                    pose: Pose {
                        translation: [0.01 * b, 0.02, 0.05 + 0.01 * a],
                        rotation: [0.0, 0.0, half.sin(), half.cos()],
                    },
                    semi_axes: [0.01, 0.01, 0.02],
                    exponents: [1.0, 1.0],
                }],
            }
        })
        .collect()
}

/// Writes one generation with `objects` objects and returns its number.
pub fn write_store(dir: &Path, objects: usize, salt: f64) -> u64 {
    let w = StoreWriter::begin(dir).unwrap();
    let h = hand();
    w.put_hand(&h).unwrap();
    for o in 0..objects {
        let name = format!("thing{o}");
        w.put_object(
            &ObjectRecord {
                mesh_hash: o as u64,
                input_hash: o as u64,
                ..test_records::object_record(&name)
            },
            &StoredMesh::default(),
            &[],
        )
        .unwrap();
        for p in &h.preshapes {
            w.put_results(
                &test_records::grasp_set(&name, &h.name, &p.name, grasps(o, &p.name, 30, salt)),
                &[],
            )
            .unwrap();
        }
    }
    w.commit(&test_records::metadata(&[("duo", &["open", "closed"])]))
        .unwrap()
}

/// A store of three objects in `dir/store` ([`serve_new_store`]): (store, service, server).
pub fn serve_three_objects(dir: &Path, tag: &str) -> (PathBuf, String, json_close::Proc) {
    let store = dir.join("store");
    std::fs::create_dir(&store).unwrap();
    let (service, server) = serve_new_store(&store, 3, tag);
    (store, service, server)
}

/// A store of `objects` objects (salt 0) written in the folder `store`, served (`--wait spin`)
/// on a fresh service named after `tag`, once it answers: (service, server).
pub fn serve_new_store(store: &Path, objects: usize, tag: &str) -> (String, json_close::Proc) {
    write_store(store, objects, 0.0);
    let service = unique_service(tag);
    let server = serve(store, &service, "spin");
    wait_ready(&mut client(&service, 2000));
    (service, server)
}

pub fn serve(store: &Path, service: &str, wait: &str) -> json_close::Proc {
    json_close::Proc(
        Command::new(BIN)
            .args(["serve", "--store"])
            .arg(store)
            .args(["--service", service, "--wait", wait, "--poll-ms", "50"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

pub fn client(service: &str, timeout_ms: u64) -> QueryClient {
    QueryClient::connect_with(
        service,
        ClientOptions {
            timeout: Duration::from_millis(timeout_ms),
            ..ClientOptions::default()
        },
    )
    .unwrap()
}

pub fn request(object: &str) -> QueryRequest {
    let mut r = QueryRequest::new(1, object, 5).unwrap();
    r.hand = ipc::write_name("duo").unwrap();
    r
}

/// Waits until the server answers `ok` (it has to start and load the store first).
pub fn wait_ready(c: &mut QueryClient) {
    wait_ready_on(c, "thing0");
}

/// Waits until the server answers `ok` to a query of `object` with the duo hand.
pub fn wait_ready_on(c: &mut QueryClient, object: &str) {
    let start = Instant::now();
    loop {
        match c.query(&request(object)) {
            Ok(r) if r.status() == Some(Status::Ok) => return,
            Ok(r) => eprintln!("not ready: {:?}", r.status()),
            Err(e) => eprintln!("not ready: {e}"),
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "server never became ready"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}
