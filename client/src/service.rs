//! The iceoryx2 services of one query endpoint, opened identically by server and clients.
//!
//! An endpoint `NAME` is three services: the request-response service `NAME` carrying
//! [`QueryRequest`] → [`QueryReply`], and two event services used only by blocking waiters:
//! `NAME/wake-server` (clients in block/hybrid mode notify it after sending a request) and
//! `NAME/reply/<client id>`, one per client (the server notifies the asking client's own
//! service after a reply to a request flagged
//! `FLAG_NOTIFY_REPLY`). Spinning peers never touch the events, so spinning costs no syscall.
//!
//! The iceoryx2 defaults (8 clients, 2 servers, 4 active requests per client) are too small;
//! every limit is set here explicitly, and both sides use the same values so that
//! `open_or_create` never fails on a mismatch.

use graspdb_schema::ipc::{QueryReply, QueryRequest};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::request_response::PortFactory as RrFactory;

/// The iceoryx2 service flavour (inter-process, single-threaded ports).
pub type Ipc = ipc::Service;

/// Default endpoint name.
pub const DEFAULT_SERVICE: &str = "graspdb/query";
/// Most client ports at once (the issue asks for at least 16).
pub const MAX_CLIENTS: usize = 64;
/// Servers at once: one live server, plus room for a crashed one whose port is not yet reclaimed
/// and a replacement starting.
pub const MAX_SERVERS: usize = 4;
/// Requests a client may have in flight (the client library uses one; a timed-out request whose
/// reply arrives late occupies a second until it is dropped).
pub const MAX_ACTIVE_REQUESTS_PER_CLIENT: usize = 4;
/// Nodes (processes or threads with their own node) at once.
pub const MAX_NODES: usize = MAX_CLIENTS + MAX_SERVERS + 8;

/// The request-response port factory of an endpoint.
pub type QueryService = RrFactory<Ipc, QueryRequest, (), QueryReply, ()>;

/// Failure to open an endpoint's services; names the service at fault.
#[derive(Debug, thiserror::Error)]
pub enum ServiceError {
    #[error("invalid service name `{name}`: {reason}")]
    Name { name: String, reason: String },
    #[error("cannot create the iceoryx2 node: {0}")]
    Node(String),
    #[error("cannot open or create service `{name}`: {reason}")]
    Open { name: String, reason: String },
    #[error("cannot create a {port} port on `{name}`: {reason}")]
    Port {
        name: String,
        port: &'static str,
        reason: String,
    },
}

impl ServiceError {
    /// Service `name` could not be opened or created; `e` is iceoryx2's error.
    pub fn open(name: &str, e: impl std::fmt::Debug) -> ServiceError {
        ServiceError::Open {
            name: name.to_string(),
            reason: format!("{e:?}"),
        }
    }

    /// A `port` port ("client", "server", "notifier", "listener") on service `name` could not
    /// be created; `e` is iceoryx2's error.
    pub fn port(name: &str, port: &'static str, e: impl std::fmt::Debug) -> ServiceError {
        ServiceError::Port {
            name: name.to_string(),
            port,
            reason: format!("{e:?}"),
        }
    }
}

fn service_name(name: &str) -> Result<ServiceName, ServiceError> {
    ServiceName::new(name).map_err(|e| ServiceError::Name {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// The iceoryx2 configuration of every graspdb node: iceoryx2's global one (its config file,
/// if any, else the defaults), with the dead-node cleanup at node creation and destruction
/// turned off.
///
/// Why: in iceoryx2 0.10 that cleanup opens the dynamic config segment of every service a dead
/// node had joined, and opening a segment whose creator was SIGKILLed between `shm_open` and
/// `ftruncate` (size 0) retries every millisecond **without bound** (`posix_shared_memory`'s
/// `open_impl` skips its timeout check on `MappingSizeIsZero`; as root, where the
/// write-only permission of a segment in creation does not stop the open, that is the branch
/// taken). A robot's connect would hang on the debris of any killed peer. So nodes do not clean
/// up on their own: the server cleans dead nodes periodically on a thread of its own
/// ([`Cleaner`]), after [`sweep_abandoned_segments`] has removed such debris.
/// The two flags are node-local: peers with iceoryx2's defaults (the Python client) interoperate.
pub fn config() -> Config {
    quiet_iceoryx_log();
    let mut c = Config::global_config().clone();
    c.global.node.cleanup_dead_nodes_on_creation = false;
    c.global.node.cleanup_dead_nodes_on_destruction = false;
    c
}

/// iceoryx2 warns on stderr, once per process, when no config file exists (the usual case:
/// its defaults are what graspdb wants); keep its log to errors unless IOX2_LOG_LEVEL says
/// otherwise. Called before anything reads iceoryx2's global config, or the warning is
/// already out: `graspdb query --via-service` printed it on every use.
fn quiet_iceoryx_log() {
    static LOG: std::sync::Once = std::sync::Once::new();
    LOG.call_once(|| set_log_level_from_env_or(LogLevel::Error));
}

/// A node for one process or thread, with [`config`]. Signal handling is left to the caller
/// (the CLI), so a library user's own SIGINT handling is not replaced.
pub fn node() -> Result<Node<Ipc>, ServiceError> {
    node_with(&config())
}

/// [`node`] with another iceoryx2 configuration (a deployment's own, or a test's private
/// namespace: another `global.prefix`); the cleanup flags are turned off as in [`config`].
/// Before the node is made, abandoned half-created segments are swept away
/// ([`sweep_abandoned_segments`], waiting at most [`ABANDONED_AFTER`] for young ones), so that
/// opening the endpoint's services cannot hang on them.
pub fn node_with(config: &Config) -> Result<Node<Ipc>, ServiceError> {
    quiet_iceoryx_log();
    let mut config = config.clone();
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    sweep_abandoned_segments_waiting(&config);
    NodeBuilder::new()
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| ServiceError::Node(format!("{e:?}")))
}

/// How long a shared-memory segment may stay empty (size 0) before it counts as abandoned by a
/// creator killed between `shm_open` and `ftruncate`. A live creator sizes it in the next
/// system call (microseconds); iceoryx2 itself gives a service in creation
/// `global.creation_timeout` (1 s by default) before it calls it hung; this is twice that.
pub const ABANDONED_AFTER: std::time::Duration = std::time::Duration::from_secs(2);

/// What [`sweep_abandoned_segments`] found.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Sweep {
    /// Empty segments older than [`ABANDONED_AFTER`], removed.
    pub removed: usize,
    /// Empty segments younger than that, left alone (a creator may be sizing them now).
    pub young: usize,
}

/// Removes the shared-memory segments of iceoryx2's namespace (`global.prefix`) that are empty
/// (size 0) and older than [`ABANDONED_AFTER`]: what a process SIGKILLed inside iceoryx2's
/// segment creation leaves. Nothing can map an empty segment, so removing it takes nothing from
/// anyone; an opener then sees "does not exist" (an `open_or_create` creates the service anew,
/// a dead-node cleanup removes the half-created service) instead of retrying forever, which
/// also frees a thread already stuck on it. Never blocks. POSIX shared memory is `/dev/shm` on
/// Linux; elsewhere this does nothing.
pub fn sweep_abandoned_segments(config: &Config) -> Sweep {
    let mut sweep = Sweep::default();
    #[cfg(target_os = "linux")]
    {
        let prefix = config.global.prefix.as_bytes();
        let Ok(dir) = std::fs::read_dir("/dev/shm") else {
            return sweep;
        };
        for entry in dir.flatten() {
            let name = entry.file_name();
            if !name.as_encoded_bytes().starts_with(prefix) {
                continue;
            }
            // symlink_metadata: the entry itself, never a link's target.
            let Ok(meta) = entry.path().symlink_metadata() else {
                continue;
            };
            if !meta.file_type().is_file() || meta.len() != 0 {
                continue;
            }
            let age = meta
                .modified()
                .ok()
                .and_then(|m| m.elapsed().ok())
                .unwrap_or_default();
            if age < ABANDONED_AFTER {
                sweep.young += 1;
            } else if std::fs::remove_file(entry.path()).is_ok() {
                sweep.removed += 1;
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = config;
    sweep
}

/// [`sweep_abandoned_segments`], repeated while young empty segments exist, for at most
/// [`ABANDONED_AFTER`] and a little: a live creator's segment grows within microseconds, a dead
/// creator's ages past the limit and is removed. Bounded; in the usual case (none) one pass.
pub fn sweep_abandoned_segments_waiting(config: &Config) -> Sweep {
    let start = std::time::Instant::now();
    let mut total = Sweep::default();
    loop {
        let s = sweep_abandoned_segments(config);
        total.removed += s.removed;
        total.young = s.young;
        if s.young == 0 || start.elapsed() > ABANDONED_AFTER + std::time::Duration::from_millis(500)
        {
            return total;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Dead-node cleanup on a thread of its own, with a node of its own, so that the caller (the
/// server loop) never waits on it: iceoryx2's cleanup can block on a half-created segment until
/// [`sweep_abandoned_segments`] (which the caller keeps running) removes it. Requests made while
/// a cleanup runs are merged into the next one.
pub struct Cleaner {
    request: std::sync::mpsc::SyncSender<()>,
    done: std::sync::mpsc::Receiver<CleanupReport>,
    config: Config,
}

/// One finished cleanup: dead nodes reclaimed, and those that could not be (another process
/// cleaning them, or missing permissions).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CleanupReport {
    pub cleanups: u64,
    pub failed: u64,
    /// Abandoned segments removed just before.
    pub removed_segments: u64,
}

impl Cleaner {
    /// Starts the cleaner thread; its node is made with `config` (see [`node_with`]).
    pub fn spawn(config: &Config) -> Result<Cleaner, ServiceError> {
        let (request, requests) = std::sync::mpsc::sync_channel::<()>(1);
        let (report, done) = std::sync::mpsc::channel();
        let (ready_tx, ready) = std::sync::mpsc::channel();
        let thread_config = config.clone();
        std::thread::Builder::new()
            .name("graspdb-cleanup".into())
            .spawn(move || {
                let node = match node_with(&thread_config) {
                    Ok(n) => {
                        let _ = ready_tx.send(Ok(()));
                        n
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                while requests.recv().is_ok() {
                    let removed_segments = sweep_abandoned_segments(&thread_config).removed as u64;
                    let state = node.try_cleanup_dead_nodes();
                    let r = CleanupReport {
                        cleanups: state.cleanups,
                        failed: state.failed_cleanups,
                        removed_segments,
                    };
                    if report.send(r).is_err() {
                        return;
                    }
                }
            })
            .map_err(|e| ServiceError::Node(format!("cannot start the cleanup thread: {e}")))?;
        match ready.recv() {
            Ok(Ok(())) => Ok(Cleaner {
                request,
                done,
                config: config.clone(),
            }),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(ServiceError::Node("the cleanup thread ended".into())),
        }
    }

    /// Asks for a cleanup (never blocks; merged with one still pending).
    pub fn request(&self) {
        let _ = self.request.try_send(());
    }

    /// Reports of the cleanups finished since the last call, summed; sweeps abandoned segments
    /// first, which unblocks a cleanup stuck on one.
    pub fn poll(&self) -> CleanupReport {
        let mut sum = CleanupReport {
            removed_segments: sweep_abandoned_segments(&self.config).removed as u64,
            ..CleanupReport::default()
        };
        while let Ok(r) = self.done.try_recv() {
            sum.cleanups += r.cleanups;
            sum.failed += r.failed;
            sum.removed_segments += r.removed_segments;
        }
        sum
    }

    /// Runs one cleanup and waits for it at most `timeout` (sweeping meanwhile); `None` when it
    /// has not finished by then (it goes on in the background, and a later [`Cleaner::poll`]
    /// reports it).
    pub fn cleanup_within(&self, timeout: std::time::Duration) -> Option<CleanupReport> {
        // Drain reports of earlier requests, so the one returned is this request's.
        let mut earlier = self.poll();
        self.request();
        let start = std::time::Instant::now();
        loop {
            match self.done.recv_timeout(std::time::Duration::from_millis(50)) {
                Ok(r) => {
                    earlier.cleanups += r.cleanups;
                    earlier.failed += r.failed;
                    earlier.removed_segments += r.removed_segments;
                    return Some(earlier);
                }
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                    earlier.removed_segments +=
                        sweep_abandoned_segments(&self.config).removed as u64;
                    if start.elapsed() >= timeout {
                        return None;
                    }
                }
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => return None,
            }
        }
    }
}

/// Opens (or creates) the request-response service with the limits above.
pub fn open_query_service(node: &Node<Ipc>, name: &str) -> Result<QueryService, ServiceError> {
    node.service_builder(&service_name(name)?)
        .request_response::<QueryRequest, QueryReply>()
        .max_clients(MAX_CLIENTS)
        .max_servers(MAX_SERVERS)
        .max_nodes(MAX_NODES)
        .max_active_requests_per_client(MAX_ACTIVE_REQUESTS_PER_CLIENT)
        .max_loaned_requests(2)
        .max_response_buffer_size(2)
        .max_borrowed_responses_per_pending_response(2)
        .enable_safe_overflow_for_requests(false)
        .enable_safe_overflow_for_responses(false)
        .open_or_create()
        .map_err(|e| ServiceError::open(name, e))
}

/// Which of the two wake-up event services.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// Clients → server: "a request is waiting".
    Server,
    /// Server → one client: "your reply is waiting". The value is the client port's
    /// `UniqueClientId::value()`, which the server reads from the request's origin.
    Client(u128),
}

fn event_name(name: &str, wake: Wake) -> String {
    match wake {
        Wake::Server => format!("{name}/wake-server"),
        Wake::Client(id) => format!("{name}/reply/{id:032x}"),
    }
}

fn open_event(
    node: &Node<Ipc>,
    name: &str,
    wake: Wake,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Ipc>, ServiceError> {
    let full = event_name(name, wake);
    node.service_builder(&service_name(&full)?)
        .event()
        .max_notifiers(MAX_CLIENTS + MAX_SERVERS)
        .max_listeners(MAX_CLIENTS + MAX_SERVERS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| ServiceError::open(&full, e))
}

/// A notifier on one of the endpoint's event services.
pub fn notifier(node: &Node<Ipc>, name: &str, wake: Wake) -> Result<Notifier<Ipc>, ServiceError> {
    open_event(node, name, wake)?
        .notifier_builder()
        .create()
        .map_err(|e| ServiceError::port(&event_name(name, wake), "notifier", e))
}

/// A listener on one of the endpoint's event services.
pub fn listener(node: &Node<Ipc>, name: &str, wake: Wake) -> Result<Listener<Ipc>, ServiceError> {
    open_event(node, name, wake)?
        .listener_builder()
        .create()
        .map_err(|e| ServiceError::port(&event_name(name, wake), "listener", e))
}

/// Whether either of the endpoint's shared services (`NAME`, `NAME/wake-server`) still exists in this machine's iceoryx2 namespace. After every server
/// and client of an endpoint has closed cleanly this is `false`: nothing is left behind.
pub fn endpoint_exists(name: &str) -> Result<bool, ServiceError> {
    use iceoryx2::service::Service as _;
    let config = iceoryx2::config::Config::global_config();
    let check = |full: &str, pattern: MessagingPattern| {
        Ipc::does_exist(&service_name(full)?, config, pattern)
            .map_err(|e| ServiceError::open(full, e))
    };
    Ok(check(name, MessagingPattern::RequestResponse)?
        || check(&event_name(name, Wake::Server), MessagingPattern::Event)?)
}
