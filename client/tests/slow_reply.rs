//! Regression test: a reply that arrives just before the server drops the request (which it
//! does right after sending) must be taken, not mistaken for a dead server. An earlier client
//! checked `PendingResponse::is_connected()` after an empty `receive()`, so a reply landing in
//! between made it reconnect and resend (a multi-millisecond stall) or fail with `NoServer`.
//!
//! The race cannot be forced from outside the client. This test has a server that answers only
//! after 200 µs, so the spinning client runs many connection checks per request, and that drops
//! every request right after its reply. It then asserts that no request ever caused a reconnect.
//! Honest limit: the race window is about 100 ns per check, and with the old code reverted the
//! test still passed in the one run tried. So it guards the slow-reply path and the
//! no-reconnect invariant, not the race itself. The fix is argued from iceoryx2's documented
//! `is_connected` semantics (see the comment at the check in `client.rs`).

use graspdb_client::ipc::{QueryReply, QueryRequest, Status};
use graspdb_client::service;
use graspdb_client::{ClientOptions, QueryClient};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

#[test]
fn a_reply_sent_just_before_the_request_is_dropped_is_not_taken_for_a_dead_server() {
    let name = format!("graspdb/test/{}/slow-reply", std::process::id());
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let server = {
        let (name, stop) = (name.clone(), stop.clone());
        std::thread::spawn(move || {
            let node = service::node().unwrap();
            let svc = service::open_query_service(&node, &name).unwrap();
            let server = svc
                .server_builder()
                .max_loaned_responses_per_request(1)
                .create()
                .unwrap();
            ready_tx.send(()).unwrap();
            let mut answered = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let Some(active) = server.receive().unwrap() else {
                    std::hint::spin_loop();
                    continue;
                };
                let req: QueryRequest = *active.payload();
                let t = std::time::Instant::now();
                while t.elapsed() < Duration::from_micros(200) {
                    std::hint::spin_loop(); // not sleep: that overshoots by ms on a busy machine
                }
                let reply = QueryReply::empty(req.request_id, Status::Ok);
                active
                    .loan_uninit()
                    .unwrap()
                    .write_payload(reply)
                    .send()
                    .unwrap();
                drop(active); // disconnects the client's pending response right after the reply
                answered += 1;
            }
            answered
        })
    };
    ready_rx.recv().unwrap();
    let mut c = QueryClient::connect_with(
        &name,
        ClientOptions {
            timeout: Duration::from_secs(2),
            ..ClientOptions::default()
        },
    )
    .unwrap();
    let mut req = QueryRequest::new(0, "thing", 1).unwrap();
    for id in 1..=400u64 {
        req.request_id = id;
        let rep = c.query(&req).unwrap();
        assert_eq!(rep.request_id, id);
        assert_eq!(rep.status(), Some(Status::Ok));
    }
    assert_eq!(
        c.reconnects(),
        0,
        "replies were taken for a dead server and the client reconnected"
    );
    drop(c);
    stop.store(true, Ordering::Relaxed);
    assert_eq!(server.join().unwrap(), 400);
}
