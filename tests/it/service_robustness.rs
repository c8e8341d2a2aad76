//! The query service with real processes: `graspdb serve` as the server, `graspdb query
//! --via-service` and in-test `QueryClient`s as clients, over small stores written through the
//! store API. Every test uses its own service name (pid + counter) and store directory, so the
//! tests run in parallel.

use graspdb_client::service::MAX_CLIENTS;
use graspdb_client::{ClientError, ClientOptions, QueryClient, WaitMode};
use graspdb_schema::ipc::{self, QueryRequest, RequestError, Status, NAME_LEN};
use graspdb_schema::SCHEMA_VERSION;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::cli::json;
use crate::common::json_close;
use crate::common::served_store;

use served_store::{
    client, request, serve, serve_new_store, unique_service, wait_ready, write_store, BIN,
};

fn query_args(store: &Path) -> Vec<String> {
    let mut v: Vec<String> = vec!["query".into(), "--store".into()];
    v.push(store.to_string_lossy().into_owned());
    v.extend(
        [
            "--object",
            "thing1",
            "--hand",
            "duo",
            "-k",
            "7",
            "--stable-only",
            "--object-pose",
            "0.3,-0.2,0.5,0,0,0.3826834,0.9238795",
            "--approach",
            "0,0,-1",
            "--max-angle",
            "120",
            "--json",
        ]
        .map(String::from),
    );
    v
}

#[test]
fn malformed_and_unknown_requests_get_error_statuses() {
    let dir = tempfile::tempdir().unwrap();
    let (service, mut server) = serve_new_store(dir.path(), 2, "malformed");
    let mut c = client(&service, 2000);

    let bad = |c: &mut QueryClient, r: QueryRequest| -> (Option<Status>, Option<RequestError>) {
        let rep = c.query(&r).unwrap();
        assert_eq!(rep.request_id, r.request_id);
        (rep.status(), RequestError::from_code(rep.detail))
    };
    let mut r = request("thing0");
    r.object_translation[0] = f32::NAN;
    assert_eq!(
        bad(&mut c, r),
        (Some(Status::BadRequest), Some(RequestError::Translation))
    );
    let mut r = request("thing0");
    r.object_rotation = [f32::NAN, 0.0, 0.0, 1.0];
    assert_eq!(
        bad(&mut c, r),
        (Some(Status::BadRequest), Some(RequestError::Rotation))
    );
    for k in [0, 33, u32::MAX] {
        let mut r = request("thing0");
        r.k = k;
        assert_eq!(
            bad(&mut c, r),
            (Some(Status::BadRequest), Some(RequestError::K))
        );
    }
    let mut r = request("thing0");
    r.object = [b'x'; NAME_LEN];
    assert_eq!(
        bad(&mut c, r),
        (Some(Status::BadRequest), Some(RequestError::ObjectName))
    );
    let mut r = request("thing0");
    r.hand = [0xFF; NAME_LEN];
    assert_eq!(
        bad(&mut c, r),
        (Some(Status::BadRequest), Some(RequestError::HandName))
    );
    let mut r = request("thing0");
    r.flags = ipc::FLAG_APPROACH_CONE;
    r.approach_axis = [0.0, 0.0, 0.0];
    assert_eq!(
        bad(&mut c, r),
        (Some(Status::BadRequest), Some(RequestError::ApproachAxis))
    );
    assert_eq!(
        bad(&mut c, request("nothing")).0,
        Some(Status::UnknownObject)
    );
    let mut r = request("thing0");
    r.hand = ipc::write_name("barrett").unwrap();
    assert_eq!(bad(&mut c, r).0, Some(Status::UnknownHand));
    let mut r = request("thing0");
    r.preshape = ipc::write_name("fist").unwrap();
    assert_eq!(bad(&mut c, r).0, Some(Status::UnknownPreshape));

    // Still alive, still right.
    let rep = c.query(&request("thing0")).unwrap();
    assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 5));
    drop(rep);
    assert!(server.0.try_wait().unwrap().is_none(), "the server exited");
}

#[test]
fn eight_client_processes_get_the_direct_query_results() {
    let dir = tempfile::tempdir().unwrap();
    let (service, _server) = serve_new_store(dir.path(), 3, "eight");

    let direct = json(
        &Command::new(BIN)
            .args(query_args(dir.path()))
            .output()
            .unwrap(),
    );
    assert!(
        !direct["grasps"].as_array().unwrap().is_empty(),
        "the query selects nothing"
    );
    let children: Vec<Child> = (0..8)
        .map(|_| {
            Command::new(BIN)
                .args(query_args(dir.path()))
                .args(["--via-service", "--service", &service, "--repeat", "300"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for ch in children {
        let via = json(&ch.wait_with_output().unwrap());
        json_close::assert_close(&direct, &via, "$");
    }
}

#[test]
fn killed_clients_do_no_harm_and_their_ports_are_reclaimed() {
    let dir = tempfile::tempdir().unwrap();
    let (service, mut server) = serve_new_store(dir.path(), 1, "killed");
    // More killed clients than the service has client slots: unless dead clients' ports are
    // reclaimed, the later ones (and the final check) could not connect.
    let mut args = query_args(dir.path());
    args[4] = "thing0".into();
    for _ in 0..MAX_CLIENTS + 4 {
        let mut ch = Command::new(BIN)
            .args(&args)
            .args([
                "--via-service",
                "--service",
                &service,
                "--repeat",
                "100000000",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(40));
        ch.kill().unwrap(); // SIGKILL, most likely mid-request
        ch.wait().unwrap();
    }
    assert!(server.0.try_wait().unwrap().is_none(), "the server died");
    let mut c = client(&service, 2000);
    let rep = c.query(&request("thing0")).unwrap();
    assert_eq!(rep.status(), Some(Status::Ok));
    drop(rep);
    let out = Command::new(BIN)
        .args(&args)
        .args(["--via-service", "--service", &service, "--repeat", "10"])
        .output()
        .unwrap();
    json(&out);
}

#[test]
fn clients_reconnect_after_a_server_restart() {
    let dir = tempfile::tempdir().unwrap();
    let (service, server) = serve_new_store(dir.path(), 1, "restart");
    let mut c = client(&service, 300);
    drop(server); // SIGKILL
    let r = c.query(&request("thing0")).map(|r| r.status());
    assert!(
        matches!(
            r,
            Err(ClientError::NoServer(_)) | Err(ClientError::Timeout { .. })
        ),
        "{r:?}"
    );
    let _again = serve(dir.path(), &service, "hybrid");
    wait_ready(&mut c);
    let rep = c.query(&request("thing0")).unwrap();
    assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 5));
}

#[test]
fn a_new_generation_is_served_without_failed_requests() {
    let dir = tempfile::tempdir().unwrap();
    let g1 = write_store(dir.path(), 1, 0.0);
    let service = unique_service("reload");
    let _server = serve(dir.path(), &service, "spin");
    let mut c = client(&service, 2000);
    wait_ready(&mut c);
    assert_eq!(c.query(&request("thing0")).unwrap().generation, g1);
    let writer = std::thread::spawn({
        let dir = dir.path().to_path_buf();
        move || write_store(&dir, 2, 1.0)
    });
    let start = Instant::now();
    let mut seen_new = false;
    while start.elapsed() < Duration::from_secs(20) {
        let rep = c.query(&request("thing0")).unwrap();
        assert_eq!(
            rep.status(),
            Some(Status::Ok),
            "a request failed during the reload"
        );
        if rep.generation > g1 {
            seen_new = true;
            break;
        }
    }
    let g2 = writer.join().unwrap();
    assert!(seen_new, "generation {g2} was never served");
    assert_eq!(
        c.query(&request("thing1")).unwrap().status(),
        Some(Status::Ok)
    );
}

#[test]
fn serve_refuses_a_missing_store_and_a_wrong_schema() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nowhere");
    let err = serve_refused(&missing, "missing");
    assert!(
        err.contains("does not exist") && err.contains("nowhere"),
        "{err}"
    );

    let store = dir.path().join("old");
    std::fs::create_dir(&store).unwrap();
    let g = write_store(&store, 1, 0.0);
    graspdb_store::generation::write_pointer(
        &store,
        graspdb_store::generation::Pointer {
            generation: g,
            schema: SCHEMA_VERSION + 1,
            store_id: graspdb_store::StoreId::new_random(),
        },
    )
    .unwrap();
    let err = serve_refused(&store, "schema");
    assert!(err.contains("schema version"), "{err}");
}

/// `graspdb serve` of `store` on a fresh service named after `tag`, asserting that it fails
/// (before serving anything); returns its stderr.
fn serve_refused(store: &Path, tag: &str) -> String {
    let out = Command::new(BIN)
        .args(["serve", "--store"])
        .arg(store)
        .args(["--service", &unique_service(tag)])
        .output()
        .unwrap();
    assert!(!out.status.success());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Sends `signal` (`-INT` or `-TERM`) to a child with the `kill` utility.
fn signal(child: &Child, signal: &str) {
    let st = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success(), "kill {signal} failed");
}

#[test]
fn serve_exits_cleanly_on_sigint_and_sigterm_in_every_wait_mode() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path(), 1, 0.0);
    for (wait, sig, name) in [
        ("spin", "-INT", "SIGINT"),
        ("block", "-TERM", "SIGTERM"),
        ("hybrid", "-INT", "SIGINT"),
        ("hybrid", "-TERM", "SIGTERM"),
    ] {
        let service = unique_service("signal");
        let mut child = Command::new(BIN)
            .args(["serve", "--store"])
            .arg(dir.path())
            .args(["--service", &service, "--wait", wait, "--poll-ms", "50"])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        {
            let mut c = client(&service, 2000);
            wait_ready(&mut c);
        } // the client's ports and node are gone: only the server holds the endpoint now
        assert!(graspdb_client::service::endpoint_exists(&service).unwrap());
        signal(&child, sig);
        let start = Instant::now();
        let status = loop {
            if let Some(st) = child.try_wait().unwrap() {
                break st;
            }
            if start.elapsed() > Duration::from_secs(10) {
                let _ = child.kill();
                panic!("{wait}: serve did not exit within 10 s of {name}");
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(status.success(), "{wait}/{name}: exit {status:?}: {err}");
        assert!(
            err.contains(&format!("stopped by {name}")),
            "{wait}/{name}: no shutdown log line: {err}"
        );
        assert!(
            !graspdb_client::service::endpoint_exists(&service).unwrap(),
            "{wait}/{name}: the endpoint's services were left behind"
        );
    }
}

/// Regression: with 8 `block` clients a request waited up to 3 s, and `graspdb bench query
/// --clients 8 --modes block` failed on the client's 1 s timeout. The server answered each
/// request as it took it, and iceoryx2 hands out the first client port's request first, so a
/// few clients that asked again at once were served over and over while the others waited.
#[test]
fn block_clients_were_starved_by_earlier_ports() {
    let dir = tempfile::tempdir().unwrap();
    write_store(dir.path(), 2, 0.0);
    let service = unique_service("starved");
    let _server = serve(dir.path(), &service, "block");
    wait_ready(&mut client(&service, 2000));
    let worst: Vec<Duration> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|i| {
                let service = &service;
                s.spawn(move || {
                    // The default options: a 1 s timeout.
                    let mut c = QueryClient::connect_with(
                        service,
                        ClientOptions {
                            wait: WaitMode::Block,
                            ..ClientOptions::default()
                        },
                    )
                    .unwrap();
                    let r = request(&format!("thing{}", i % 2));
                    let (mut worst, end) =
                        (Duration::ZERO, Instant::now() + Duration::from_secs(5));
                    while Instant::now() < end {
                        let t = Instant::now();
                        let reply = c.query(&r).unwrap_or_else(|e| panic!("client {i}: {e}"));
                        assert_eq!(reply.status(), Some(Status::Ok));
                        worst = worst.max(t.elapsed());
                    }
                    worst
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    eprintln!("slowest round trip of each client: {worst:?}");
}
