//! The iceoryx2 query server.
//!
//! One thread owns the server port and answers requests in place in loaned shared-memory
//! samples (no copy of the reply). The index is an `Arc<GraspIndex>` that the loop swaps when
//! a new one arrives on a channel ([`QueryServer::reload_channel`]): the reload thread
//! (`crate::source::spawn_reloader`) builds the new index beside the old one, so a swap costs
//! the loop one pointer store and requests never wait for a build.
//!
//! Wait modes: `spin` busy-polls (lowest latency, one core busy for as long as the server
//! runs; it yields the core between polls once idle, so other threads still run); `block`
//! sleeps on the `wake-server` event that clients send when the server may be asleep (no CPU
//! while idle, a wake-up of tens of µs per request); `hybrid` spins for
//! [`ServerOptions::hybrid_spin`] after the last request, then blocks (the default: spin's
//! latency while a robot is asking, no CPU while it is not).

use crate::answer::answer;
use crate::index::GraspIndex;
use graspdb_client::service::{self, Ipc, ServiceError, Wake};
use graspdb_client::wait::Backoff;
use graspdb_client::WaitMode;
use graspdb_schema::ipc::{QueryReply, QueryRequest, FLAG_NOTIFY_REPLY};
use iceoryx2::active_request::ActiveRequest;
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The longest a blocked server sleeps without a notification before it looks at its `stop`
/// flag and housekeeping again. Not a serving tick: requests wake the server themselves.
pub const STOP_CHECK: Duration = Duration::from_millis(50);

/// Server settings.
#[derive(Debug, Clone)]
pub struct ServerOptions {
    /// Endpoint name (default `graspdb/query`).
    pub service: String,
    pub wait: WaitMode,
    /// In hybrid mode, how long to spin after the last request before blocking.
    pub hybrid_spin: Duration,
    /// How often dead clients' resources are reclaimed.
    pub cleanup_interval: Duration,
}

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            service: service::DEFAULT_SERVICE.to_string(),
            wait: WaitMode::Hybrid,
            hybrid_spin: Duration::from_micros(500),
            cleanup_interval: Duration::from_millis(500),
        }
    }
}

/// A failure of the server itself (never caused by a request).
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    #[error(transparent)]
    Service(#[from] ServiceError),
    #[error("iceoryx2 {op} failed on `{service}`: {reason}")]
    Ipc {
        service: String,
        op: &'static str,
        reason: String,
    },
}

/// Counters, for logs and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServerStats {
    /// Requests answered (any status).
    pub answered: u64,
    /// Replies that could not be sent (the client went away).
    pub send_failures: u64,
    /// Reply loans that failed and were retried.
    pub loan_retries: u64,
    /// Requests left without a reply because every loan attempt failed (logged as a warning;
    /// the client sees its request dropped).
    pub loan_failures: u64,
    /// Index swaps.
    pub reloads: u64,
    /// Dead nodes whose resources were reclaimed.
    pub cleanups: u64,
    /// Empty shared-memory segments left by processes killed while creating them, removed
    /// (`graspdb_client::service::sweep_abandoned_segments`).
    pub abandoned_segments: u64,
}

/// The query server of one endpoint.
pub struct QueryServer {
    options: ServerOptions,
    // Field order is drop order: ports before the node.
    server: Server<Ipc, QueryRequest, (), QueryReply, ()>,
    wake_listener: Listener<Ipc>,
    /// Notifiers on the per-client reply events, opened on a client's first
    /// `FLAG_NOTIFY_REPLY` request, keyed by its client id.
    reply_notifiers: HashMap<u128, Notifier<Ipc>>,
    _service: service::QueryService,
    node: Node<Ipc>,
    /// Dead-node cleanup on its own thread (iceoryx2's can block on a half-created segment
    /// until the loop's sweep removes it; the loop never waits for it).
    cleaner: service::Cleaner,
    index: Option<Arc<GraspIndex>>,
    updates: Option<mpsc::Receiver<Arc<GraspIndex>>>,
    /// Replaced indexes go here to be freed on another thread (freeing a large index takes
    /// longer than a request; the loop must not do it).
    retired: Option<mpsc::Sender<Arc<GraspIndex>>>,
    stats: ServerStats,
    /// Fault injection for tests: this many coming reply loans fail as if the shared memory
    /// were exhausted.
    failing_loans: u32,
    /// The requests taken by one [`QueryServer::serve_pending`], kept to reuse its allocation.
    batch: Vec<Request>,
}

/// A received request, holding its client's sample until it is answered.
type Request = ActiveRequest<Ipc, QueryRequest, (), QueryReply, ()>;

/// Most requests one [`QueryServer::serve_pending`] takes before it answers them: every client
/// port's every request in flight.
pub const MAX_BATCH: usize = service::MAX_CLIENTS * service::MAX_ACTIVE_REQUESTS_PER_CLIENT;

/// Attempts to loan a reply sample before a request is given up (the loan fails only when the
/// server's data segment is exhausted, which the service limits should prevent; a retry after
/// a yield lets clients release borrowed replies).
pub const LOAN_ATTEMPTS: u32 = 4;

/// How long a starting server waits for the dead-node cleanup before it serves anyway.
pub const STARTUP_CLEANUP: Duration = Duration::from_secs(3);

impl QueryServer {
    /// Opens the endpoint and creates the server port. `index` may be `None` (requests are then
    /// answered `NotReady` until one arrives on the reload channel).
    pub fn new(
        options: ServerOptions,
        index: Option<Arc<GraspIndex>>,
    ) -> Result<QueryServer, ServerError> {
        let node = service::node()?;
        // A crashed predecessor leaves its ports in the service; reclaim them before counting,
        // but never wait for that without bound (see `service::config`).
        let cleaner = service::Cleaner::spawn(&service::config())?;
        let mut stats = ServerStats::default();
        match cleaner.cleanup_within(STARTUP_CLEANUP) {
            Some(r) => {
                stats.cleanups += r.cleanups;
                stats.abandoned_segments += r.removed_segments;
            }
            None => tracing::warn!(
                "the dead-node cleanup did not finish within {STARTUP_CLEANUP:?}; serving anyway, \
                 it goes on in the background"
            ),
        }
        let svc = service::open_query_service(&node, &options.service)?;
        let server = svc
            .server_builder()
            .max_loaned_responses_per_request(1)
            .create()
            .map_err(|e| ServiceError::port(&options.service, "server", e))?;
        let wake_listener = service::listener(&node, &options.service, Wake::Server)?;
        Ok(QueryServer {
            options,
            server,
            wake_listener,
            reply_notifiers: HashMap::new(),
            _service: svc,
            node,
            cleaner,
            index,
            updates: None,
            retired: None,
            stats,
            failing_loans: 0,
            batch: Vec::with_capacity(MAX_BATCH),
        })
    }

    /// A sender for new indexes; the loop swaps to each index it receives. The replaced index
    /// is freed on a `graspdb-retire` thread (when that thread cannot be started, the loop
    /// frees it itself).
    pub fn reload_channel(&mut self) -> mpsc::Sender<Arc<GraspIndex>> {
        let (tx, rx) = mpsc::channel();
        self.updates = Some(rx);
        if self.retired.is_none() {
            let (rtx, rrx) = mpsc::channel::<Arc<GraspIndex>>();
            let spawned = std::thread::Builder::new()
                .name("graspdb-retire".into())
                .spawn(move || while rrx.recv().is_ok() {});
            if spawned.is_ok() {
                self.retired = Some(rtx);
            }
        }
        tx
    }

    /// The index currently served.
    pub fn index(&self) -> Option<&Arc<GraspIndex>> {
        self.index.as_ref()
    }

    pub fn stats(&self) -> ServerStats {
        self.stats
    }

    pub fn options(&self) -> &ServerOptions {
        &self.options
    }

    /// Fault injection (tests): makes the next `n` reply loans fail, to exercise the retry and
    /// the counted, logged give-up of [`Self::serve_pending`].
    #[doc(hidden)]
    pub fn fail_next_loans(&mut self, n: u32) {
        self.failing_loans = n;
    }

    /// Swaps in the newest index waiting on the reload channel, if any.
    fn take_update(&mut self) {
        let Some(rx) = &self.updates else { return };
        let mut newest = None;
        while let Ok(ix) = rx.try_recv() {
            newest = Some(ix);
        }
        if let Some(ix) = newest {
            let generation = ix.generation();
            let old = self.index.replace(ix);
            self.stats.reloads += 1;
            if let (Some(old), Some(retired)) = (old, &self.retired) {
                // Freed on the retire thread; if that thread is gone it is freed here.
                let _ = retired.send(old);
            }
            tracing::info!(generation, "serving a new index");
        }
    }

    /// Answers every request waiting now. Returns how many were taken (answered, or given up
    /// after failed loans).
    ///
    /// Every waiting request is taken first and only then are they answered. iceoryx2's
    /// `receive` returns a request of the first client port that has one, so answering each at
    /// once let the first few clients, asking again as soon as they had their reply, be served
    /// over and over while a later port's request waited: with 8 `block` clients on 2 cores a
    /// request waited up to 3 s (regression test
    /// `service_robustness::block_clients_were_starved_by_earlier_ports`). Taken together,
    /// each waiting request is answered before any client's next one.
    pub fn serve_pending(&mut self) -> Result<usize, ServerError> {
        let mut batch = std::mem::take(&mut self.batch);
        while batch.len() < MAX_BATCH {
            match self.server.receive() {
                Ok(Some(a)) => batch.push(a),
                Ok(None) => break,
                Err(e) => {
                    // A broken connection to one client must not stop the server.
                    tracing::debug!("receive: {e:?}");
                    break;
                }
            }
        }
        let n = batch.len();
        for active in batch.drain(..) {
            self.answer_request(active);
        }
        self.batch = batch;
        Ok(n)
    }

    /// Answers one request in a loaned reply sample and wakes its client when it asked to be.
    fn answer_request(&mut self, active: Request) {
        // Copy the request out of the client's memory first: its bytes cannot then
        // change between validation and use.
        let req: QueryRequest = *active.payload();
        let origin = active.origin().value();
        // Every request gets a reply: a failed loan is retried; only when every attempt
        // fails is the request dropped, counted and logged.
        let mut attempt = 0;
        let loaned = loop {
            attempt += 1;
            let r = if self.failing_loans > 0 {
                self.failing_loans -= 1;
                Err("injected loan failure".to_string())
            } else {
                active.loan_uninit().map_err(|e| format!("{e:?}"))
            };
            match r {
                Ok(r) => break Ok(r),
                Err(e) if attempt >= LOAN_ATTEMPTS => break Err(e),
                Err(_) => {
                    self.stats.loan_retries += 1;
                    std::thread::yield_now();
                }
            }
        };
        let mut resp = match loaned {
            Ok(r) => r,
            Err(e) => {
                self.stats.loan_failures += 1;
                tracing::warn!(
                    request_id = req.request_id,
                    client = format!("{origin:032x}"),
                    attempts = LOAN_ATTEMPTS,
                    "no reply sent: the reply loan failed: {e}"
                );
                return;
            }
        };
        self.stats.answered += 1;
        let slot = resp.payload_mut();
        // SAFETY: QueryReply is plain old data (integers, floats and arrays of them), so the
        // all-zero bit pattern is a valid value; after write_bytes the slot is initialised.
        let reply = unsafe {
            slot.as_mut_ptr().write_bytes(0, 1);
            slot.assume_init_mut()
        };
        answer(self.index.as_deref(), &req, reply);
        // SAFETY: fully initialised just above.
        let resp = unsafe { resp.assume_init() };
        if let Err(e) = resp.send() {
            tracing::debug!("send reply: {e:?}");
            self.stats.send_failures += 1;
        }
        if req.flags & FLAG_NOTIFY_REPLY != 0 {
            self.notify_client(origin);
        }
    }

    /// Wakes the one client waiting for the reply just sent. A client whose event cannot be
    /// opened is not woken; it still finds its reply on its next 10 ms poll.
    fn notify_client(&mut self, client: u128) {
        if !self.reply_notifiers.contains_key(&client) {
            match service::notifier(&self.node, &self.options.service, Wake::Client(client)) {
                Ok(n) => {
                    self.reply_notifiers.insert(client, n);
                }
                Err(e) => {
                    tracing::debug!("reply event of client {client:032x}: {e}");
                    return;
                }
            }
        }
        if let Some(n) = self.reply_notifiers.get(&client) {
            let _ = n.notify();
        }
    }

    fn housekeeping(&mut self) {
        // Clients come and go; forget the notifiers of departed ones now and then (live
        // clients' notifiers are reopened on their next blocking request).
        if self.reply_notifiers.len() > service::MAX_CLIENTS {
            self.reply_notifiers.clear();
        }
        // Collect the cleanups finished since the last time (the poll sweeps abandoned
        // segments first, which frees a cleanup stuck on one), then ask for the next.
        let r = self.cleaner.poll();
        if r.cleanups > 0 || r.removed_segments > 0 {
            tracing::info!(
                cleanups = r.cleanups,
                abandoned_segments = r.removed_segments,
                "reclaimed dead nodes"
            );
        }
        self.stats.cleanups += r.cleanups;
        self.stats.abandoned_segments += r.removed_segments;
        self.cleaner.request();
    }

    /// Serves until `stop` is set (checked at least every [`STOP_CHECK`] while blocked).
    ///
    /// The loop has no fixed tick. Spinning polls the request port, spinning for
    /// [`graspdb_client::wait::SPINS_BEFORE_YIELD`] polls and then yielding the core between polls
    /// (so more spinners than cores still take turns within microseconds). Blocking sleeps on
    /// the one `wake-server` listener until a client's notification, or at the latest until the
    /// next housekeeping is due ([`ServerOptions::cleanup_interval`]); a new index waiting on the
    /// reload channel needs no wake-up, because it is swapped in before every batch of answers.
    pub fn run(&mut self, stop: &AtomicBool) -> Result<(), ServerError> {
        let mut last_request = Instant::now();
        let mut last_cleanup = Instant::now();
        let mut backoff = Backoff::default();
        let mut loops: u32 = 0;
        while !stop.load(Ordering::Relaxed) {
            loops = loops.wrapping_add(1);
            if loops.is_multiple_of(4096) && last_cleanup.elapsed() > self.options.cleanup_interval
            {
                self.housekeeping();
                last_cleanup = Instant::now();
            }
            self.take_update();
            let n = self.serve_pending()?;
            if n > 0 {
                backoff.reset();
                if self.options.wait == WaitMode::Hybrid {
                    last_request = Instant::now();
                }
                continue;
            }
            let blocking = match self.options.wait {
                WaitMode::Spin => false,
                WaitMode::Block => true,
                WaitMode::Hybrid => {
                    backoff.yielding() && last_request.elapsed() > self.options.hybrid_spin
                }
            };
            if !blocking {
                backoff.snooze();
                continue;
            }
            // Asleep until a client's notification or the next housekeeping. Notifications
            // that arrived while spinning are consumed here at once, and the port is polled
            // again before sleeping, so a request sent just before is never left waiting.
            let _ = self.wake_listener.try_wait(|_| {});
            self.take_update();
            if self.serve_pending()? > 0 {
                backoff.reset();
                last_request = Instant::now();
                continue;
            }
            let due = self
                .options
                .cleanup_interval
                .saturating_sub(last_cleanup.elapsed())
                .clamp(Duration::from_millis(1), STOP_CHECK);
            if let Err(e) = self.wake_listener.timed_wait(|_| {}, due) {
                tracing::debug!("wait: {e:?}");
                std::thread::sleep(Duration::from_micros(100));
            }
            if last_cleanup.elapsed() > self.options.cleanup_interval {
                self.housekeeping();
                last_cleanup = Instant::now();
            }
        }
        Ok(())
    }
}
