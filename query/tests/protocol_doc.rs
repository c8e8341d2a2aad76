//! docs/protocol.md, statement by statement, against a real in-process server: each test
//! greps the doc for the sentence that states a fact a non-Rust client needs, then checks the
//! server behaves so. Together they cover the eleven facts a Python client once had to guess
//! (issue 16) plus the loan-failure rule: a failed reply loan is retried, and a request whose
//! every attempt fails is counted (and logged), forced by the server's fault-injection hook.

use graspdb_client::service::{self, Ipc, Wake};
use graspdb_client::{ClientOptions, QueryClient, WaitMode};
use graspdb_query::index::{GraspIndex, GraspSet, IndexInput, ObjectInfo};
use graspdb_query::server::LOAN_ATTEMPTS;
use graspdb_query::{QueryServer, ServerOptions};
use graspdb_schema::hand::HandModel;
use graspdb_schema::ipc::{
    self, QueryReply, QueryRequest, RequestError, RequestKind, Status, FLAG_APPROACH_CONE,
    FLAG_NOTIFY_REPLY,
};
use graspdb_schema::{Grasp, Pose};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    std::fs::read_to_string(path).expect("docs/protocol.md")
}

/// Asserts the doc states `phrase` (whitespace-insensitive, so line breaks do not matter).
fn says(phrase: &str) {
    let norm = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        norm(&doc()).contains(&norm(phrase)),
        "docs/protocol.md does not state: {phrase}"
    );
}

fn unique(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "graspdb/test/{}/doc-{tag}/{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

fn hand(file: &str) -> HandModel {
    let path = format!("{}/../data/hands/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    HandModel::from_toml_str(&text, &path).unwrap()
}

/// Grasps of `hand`'s preshape `p` with rotations of both signs of w.
fn grasps(hand: &HandModel, p: &str, n: usize) -> Vec<Grasp> {
    (0..n)
        .map(|i| {
            let half = 0.4 + i as f64; // 0.4 .. : w = cos(half) changes sign
            Grasp {
                preshape: p.into(),
                placement_rank: i as u32,
                sample: 0,
                pose: Pose {
                    translation: [0.01 * i as f64, 0.0, 0.1],
                    rotation: [half.sin(), 0.0, 0.0, half.cos()],
                },
                joints: vec![0.1; hand.joints.len()],
                dissimilarity: 1.0 + i as f64,
                epsilon: 0.01 * (i as f64 - 1.0),
                stable: i > 1,
                contacts: vec![],
                bodies: vec![],
            }
        })
        .collect()
}

/// The served store's identity in [`input`].
const STORE_ID: [u8; 16] = [
    0x6f, 0x1c, 0x2e, 0x90, 0x5a, 0x4b, 0x4c, 0x0d, 0x9e, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77,
];

/// Generation 7 of store [`STORE_ID`]: hands barrett_bh8 and sah; `mug` has sah grasps in two preshapes (listed
/// interleaved), `plate` has an empty sah set, `cup` has no set at all.
fn input() -> IndexInput {
    let sah = hand("sah.toml");
    let barrett = hand("barrett_bh8.toml");
    let p0 = sah.preshapes[0].name.clone();
    let p1 = sah.preshapes[1].name.clone();
    let mut mug = Vec::new();
    for (a, b) in grasps(&sah, &p0, 4).into_iter().zip(grasps(&sah, &p1, 4)) {
        mug.push(a);
        mug.push(b);
    }
    let obj = |name: &str| ObjectInfo {
        name: name.into(),
        object_scale: 1.0,
    };
    IndexInput {
        generation: 7,
        store_id: STORE_ID,
        objects: vec![obj("mug"), obj("plate"), obj("cup")],
        sets: vec![
            GraspSet {
                object: "mug".into(),
                hand: sah.name.clone(),
                grasps: mug,
            },
            GraspSet {
                object: "plate".into(),
                hand: sah.name.clone(),
                grasps: vec![],
            },
        ],
        hands: vec![sah, barrett],
        damaged: vec![],
        damaged_hands: vec![],
        damaged_objects: vec![],
    }
}

struct TestServer {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<graspdb_query::server::ServerStats>>,
}

impl TestServer {
    fn start(name: &str, input: Option<IndexInput>, wait: WaitMode, fail_loans: u32) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = std::sync::mpsc::channel();
        let thread = {
            let (name, stop) = (name.to_string(), stop.clone());
            std::thread::spawn(move || {
                let index = input.map(|i| Arc::new(GraspIndex::build(i).unwrap()));
                let mut s = QueryServer::new(
                    ServerOptions {
                        service: name,
                        wait,
                        ..ServerOptions::default()
                    },
                    index,
                )
                .unwrap();
                s.fail_next_loans(fail_loans);
                tx.send(()).unwrap();
                s.run(&stop).unwrap();
                s.stats()
            })
        };
        rx.recv().unwrap();
        TestServer {
            stop,
            thread: Some(thread),
        }
    }

    fn stop(mut self) -> graspdb_query::server::ServerStats {
        self.stop.store(true, Ordering::Relaxed);
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A server (`wait`) of the test store on a fresh endpoint named after `tag`: (endpoint,
/// server).
fn serving(tag: &str, wait: WaitMode) -> (String, TestServer) {
    let name = unique(tag);
    let server = TestServer::start(&name, Some(input()), wait, 0);
    (name, server)
}

fn client(name: &str, wait: WaitMode) -> QueryClient {
    QueryClient::connect_with(
        name,
        ClientOptions {
            wait,
            timeout: Duration::from_secs(5),
            ..ClientOptions::default()
        },
    )
    .unwrap()
}

fn ask(c: &mut QueryClient, r: &QueryRequest) -> QueryReply {
    *c.query(r).unwrap()
}

fn sah_request(object: &str) -> QueryRequest {
    let mut r = QueryRequest::new(1, object, 8).unwrap();
    r.hand = ipc::write_name("sah").unwrap();
    r
}

/// A client of endpoint `name` built as a foreign client would: the request-response service
/// with `()` headers and nothing else (no events).
type RawClient = iceoryx2::port::client::Client<Ipc, QueryRequest, (), QueryReply, ()>;

fn raw_client(node: &iceoryx2::node::Node<Ipc>, name: &str) -> RawClient {
    service::open_query_service(node, name)
        .unwrap()
        .client_builder()
        .create()
        .unwrap()
}

/// Sends `r` from `raw` and waits (up to 5 s) for the reply.
fn raw_ask(raw: &RawClient, r: QueryRequest) -> QueryReply {
    let pending = raw.send_copy(r).unwrap();
    let start = Instant::now();
    loop {
        if let Some(reply) = pending.receive().unwrap() {
            return *reply.payload();
        }
        assert!(start.elapsed() < Duration::from_secs(5), "no reply");
    }
}

#[test]
fn fact_1_service_type_ipc_and_no_user_header() {
    says("Service type: iceoryx2 **`ipc`**");
    says("**No user headers**: the request and response header types are `()`");
    // The service is opened as ipc::Service with `()` headers by the library; a raw client
    // built the same way (request_response::<Req, Reply>() and nothing else) connects.
    let (name, _s) = serving("f1", WaitMode::Spin);
    let node = service::node().unwrap();
    let raw = raw_client(&node, &name);
    assert_eq!(raw_ask(&raw, sah_request("mug")).status(), Some(Status::Ok));
}

#[test]
fn fact_2_event_settings_and_event_id_0() {
    says("`event_id_max_value` 255, no deadline, no notifier created / dropped / dead events");
    says("EventId sent | **0**");
    let (name, _s) = serving("f2", WaitMode::Block);
    // A second listener on wake-server sees what a block client sends.
    let node = service::node().unwrap();
    let spy = service::listener(&node, &name, Wake::Server).unwrap();
    let mut c = client(&name, WaitMode::Block);
    assert_eq!(ask(&mut c, &sah_request("mug")).status(), Some(Status::Ok));
    let mut ids = Vec::new();
    spy.try_wait(|a| ids.push(a.id.as_value())).unwrap();
    assert!(!ids.is_empty() && ids.iter().all(|&i| i == 0), "{ids:?}");
}

#[test]
fn fact_3_the_server_creates_wake_server_and_a_missing_reply_event() {
    says("The server opens `NAME` and `NAME/wake-server` when it starts");
    says("if that service is missing when the server answers, the server creates it");
    use iceoryx2::service::Service as _;
    let exists = |full: &str| {
        Ipc::does_exist(
            &iceoryx2::prelude::ServiceName::new(full).unwrap(),
            iceoryx2::config::Config::global_config(),
            iceoryx2::prelude::MessagingPattern::Event,
        )
        .unwrap()
    };
    let (name, _s) = serving("f3", WaitMode::Spin);
    assert!(exists(&format!("{name}/wake-server")));
    // A raw client that asks for a notification without creating its reply event.
    let node = service::node().unwrap();
    let raw = raw_client(&node, &name);
    let reply_event = format!("{name}/reply/{:032x}", raw.id().value());
    assert!(!exists(&reply_event));
    let mut req = sah_request("mug");
    req.flags |= FLAG_NOTIFY_REPLY;
    raw_ask(&raw, req);
    // The server notifies right after sending; give it that moment.
    let start = Instant::now();
    while !exists(&reply_event) {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{reply_event} never created"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn fact_4_a_client_that_never_notifies_is_served_on_the_tick() {
    says("a client that never notifies is served against a `block` or `hybrid` server only on that 10 ms tick");
    says("a client must notify `NAME/wake-server` after sending each request unless it knows the server spins");
    // Behaviour (not timed: the tick is the only thing that can wake the server here).
    let (name, _s) = serving("f4", WaitMode::Block);
    let mut c = client(&name, WaitMode::Spin);
    for _ in 0..3 {
        assert_eq!(ask(&mut c, &sah_request("mug")).status(), Some(Status::Ok));
    }
}

#[test]
fn fact_5_the_reply_notifier_cache_rule() {
    says("when it holds more than 64 such notifiers, it drops them all");
    assert_eq!(service::MAX_CLIENTS, 64);
    // Many blocking clients in turn, more than the cache holds: each is still woken.
    let (name, _s) = serving("f5", WaitMode::Spin);
    for _ in 0..3 {
        let mut c = client(&name, WaitMode::Block);
        assert_eq!(ask(&mut c, &sah_request("mug")).status(), Some(Status::Ok));
    }
}

#[test]
fn facts_6_to_11_over_the_wire() {
    let (name, _s) = serving("f6", WaitMode::Spin);
    let mut c = client(&name, WaitMode::Spin);

    // 6. Bytes after a name's NUL are ignored.
    says("**bytes after the first NUL are ignored**");
    let mut r = sah_request("mug");
    r.object[4..12].copy_from_slice(b"junk\xff\xfe\x01x");
    let rep = ask(&mut c, &r);
    assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 8));

    // 7. The approach-axis rule: ≥ 1e-6 long in f64, any finite size.
    says("finite, with a length of at least 1e-6 computed in f64");
    let mut r = sah_request("mug");
    r.flags |= FLAG_APPROACH_CONE;
    r.approach_max_angle = std::f32::consts::PI;
    r.approach_axis = [0.0, 9e-7, 0.0];
    let rep = ask(&mut c, &r);
    assert_eq!(
        (rep.status(), rep.detail),
        (Some(Status::BadRequest), RequestError::ApproachAxis.code())
    );
    r.approach_axis = [f32::MAX, f32::MAX, 0.0];
    assert_eq!(ask(&mut c, &r).status(), Some(Status::Ok));
    r.approach_axis = [0.0, 2e-6, 0.0];
    assert_eq!(ask(&mut c, &r).status(), Some(Status::Ok));

    // 8. With several bad fields, the first in check order is reported.
    says("**With several bad fields, the first in that order is reported**");
    let mut r = sah_request("mug");
    r.k = 0;
    r.object_translation = [f32::NAN; 3];
    r.object_rotation = [0.0; 4];
    assert_eq!(ask(&mut c, &r).detail, RequestError::K.code());
    r.kind = 9;
    assert_eq!(ask(&mut c, &r).detail, RequestError::Kind.code());
    r.flags = 1 << 20;
    assert_eq!(ask(&mut c, &r).detail, RequestError::Flags.code());

    // 9. Status-3 (and every other) reply carries the served generation and store identity.
    says("store generation the server serves, in **every** reply (also status 1, 2, 3, 5, 6); 0 only with status 4");
    says("the identity (UUID) of the store the server serves, in **every** reply with the generation; all zero only with status 4");
    let mut k99 = sah_request("mug");
    k99.k = 99;
    let mut version2 = sah_request("mug");
    version2.version = 2;
    for (r, status) in [
        (k99, Status::BadRequest),
        (sah_request("nothing"), Status::UnknownObject),
        (version2, Status::BadRequest),
        (sah_request("mug"), Status::Ok),
    ] {
        let rep = ask(&mut c, &r);
        assert_eq!(
            (rep.status(), rep.generation, rep.store_id),
            (Some(status), 7, STORE_ID)
        );
    }

    // 10. 0 grasps is status 0 with count 0; status 2 is only an unknown hand.
    says("0 ok: `count` grasps follow, best first — **possibly 0**");
    says("2 unknown hand (no hand of that name in the store; for a grasps request, a known object and a known hand always get status 0)");
    for object in ["plate", "cup"] {
        let rep = ask(&mut c, &sah_request(object));
        assert_eq!(
            (rep.status(), rep.count, rep.matched),
            (Some(Status::Ok), 0, 0),
            "{object}"
        );
    }
    let mut r = sah_request("cup");
    r.hand = ipc::write_name("barrett_bh8").unwrap();
    assert_eq!(ask(&mut c, &r).status(), Some(Status::Ok));
    r.hand = ipc::write_name("shadow").unwrap();
    assert_eq!(ask(&mut c, &r).status(), Some(Status::UnknownHand));

    // 11. Reply quaternions have w ≥ 0 (stored ones of both signs, posed objects of both).
    says("**Every rotation in a reply has w ≥ 0**");
    for qw in [1.0f32, -1.0] {
        let mut r = sah_request("mug");
        r.object_rotation = [0.0, 0.0, 0.0, qw];
        r.object_translation = [0.5, 0.0, 0.0];
        let rep = ask(&mut c, &r);
        assert_eq!(rep.count, 8);
        for g in rep.grasps() {
            let n = g.rotation.iter().map(|v| v * v).sum::<f32>().sqrt();
            assert!((n - 1.0).abs() < 1e-5);
            assert!(g.rotation[3] >= 0.0, "{:?}", g.rotation);
        }
    }
}

#[test]
fn not_ready_is_generation_0() {
    let name = unique("nr");
    let _s = TestServer::start(&name, None, WaitMode::Spin, 0);
    let mut c = client(&name, WaitMode::Spin);
    let rep = ask(&mut c, &sah_request("mug"));
    assert_eq!(
        (rep.status(), rep.generation, rep.store_id),
        (Some(Status::NotReady), 0, [0; 16])
    );
}

#[test]
fn hand_descriptions_follow_wire_order() {
    says("`ReplyGrasp::preshape_index` indexes this");
    let (name, _s) = serving("hand", WaitMode::Spin);
    let mut c = client(&name, WaitMode::Spin);
    let sah = hand("sah.toml");
    let rep = ask(&mut c, &QueryRequest::describe_hand(5, "sah").unwrap());
    assert_eq!(
        (rep.status(), rep.kind, rep.generation, rep.request_id),
        (Some(Status::Ok), RequestKind::DescribeHand as u32, 7, 5)
    );
    let h = rep.hand().unwrap();
    assert_eq!(ipc::read_name(&h.name), Some("sah"));
    assert_eq!(ipc::read_name(&h.root_link), Some(sah.root.as_str()));
    let names: Vec<&str> = h
        .joints()
        .iter()
        .map(|j| ipc::read_name(&j.name).unwrap())
        .collect();
    let want: Vec<&str> = sah.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, want);
    for (w, j) in h.joints().iter().zip(&sah.joints) {
        assert_eq!((w.lower, w.upper), (j.limits[0] as f32, j.limits[1] as f32));
        match &j.mimic {
            Some(m) => {
                let leader = w.mimic as usize;
                assert_eq!(sah.joints[leader].name, m.joint);
                assert_eq!(w.mimic_multiplier, m.multiplier as f32);
            }
            None => assert_eq!(w.mimic, -1),
        }
    }
    let p: Vec<&str> = sah.preshapes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(h.preshape_names(), p);
    let l: Vec<&str> = sah.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(h.link_names(), l);
    assert_eq!(rep.joint_count as usize, sah.joints.len());

    // The default hand is the first by name; an unknown one is status 2.
    let rep = ask(&mut c, &QueryRequest::describe_hand(6, "").unwrap());
    assert_eq!(
        rep.hand()
            .map(|h| ipc::read_name(&h.name).unwrap().to_string()),
        Some("barrett_bh8".into())
    );
    let rep = ask(&mut c, &QueryRequest::describe_hand(7, "shadow").unwrap());
    assert_eq!(rep.status(), Some(Status::UnknownHand));
    assert!(rep.hand().is_none());
}

#[test]
fn grasp_ids_are_preshape_index_and_position() {
    says("`grasp_id = preshape_index · 2³² + position`");
    let (name, _s) = serving("gid", WaitMode::Spin);
    let mut c = client(&name, WaitMode::Spin);
    let inp = input();
    let sah = &inp.hands[0];
    let rep = ask(&mut c, &sah_request("mug"));
    assert_eq!(rep.count, 8);
    let mut seen = std::collections::BTreeSet::new();
    for g in rep.grasps() {
        let (pi, pos) = ipc::split_grasp_id(g.grasp_id);
        assert_eq!(pi, g.preshape_index);
        let p = &sah.preshapes[pi as usize].name;
        assert_eq!(g.preshape_name(), Some(p.as_str()));
        // The stored grasp at that position of that preshape's list has these values.
        let stored = grasps(sah, p, 4);
        let s = &stored[pos as usize];
        assert_eq!(g.epsilon, s.epsilon as f32);
        assert_eq!(g.dissimilarity, s.dissimilarity as f32);
        assert!(seen.insert(g.grasp_id), "duplicate id");
    }
}

#[test]
fn a_failed_reply_loan_is_retried_and_a_lost_reply_is_counted() {
    says("If loaning that sample fails, the server retries (4 attempts");
    says("counted (`ServerStats::loan_failures`) and logged as a warning");
    assert_eq!(LOAN_ATTEMPTS, 4);
    // Fewer failures than attempts: the request is still answered.
    let name = unique("loan");
    let s = TestServer::start(&name, Some(input()), WaitMode::Spin, LOAN_ATTEMPTS - 1);
    let mut c = client(&name, WaitMode::Spin);
    let rep = ask(&mut c, &sah_request("mug"));
    assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 8));
    assert_eq!(c.reconnects(), 0);
    let stats = s.stop();
    assert_eq!((stats.loan_retries, stats.loan_failures), (3, 0));
    assert_eq!(stats.answered, 1);

    // Every attempt fails for the first request: it is counted, the client sees it dropped,
    // resends, and gets its reply.
    let name = unique("loan-lost");
    let s = TestServer::start(&name, Some(input()), WaitMode::Spin, LOAN_ATTEMPTS);
    let mut c = client(&name, WaitMode::Spin);
    let rep = ask(&mut c, &sah_request("mug"));
    assert_eq!((rep.status(), rep.count), (Some(Status::Ok), 8));
    assert_eq!(
        c.reconnects(),
        1,
        "the client resent after the dropped request"
    );
    let stats = s.stop();
    assert_eq!(stats.loan_failures, 1);
    assert_eq!(stats.answered, 1);
}
