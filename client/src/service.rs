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

fn service_name(name: &str) -> Result<ServiceName, ServiceError> {
    ServiceName::new(name).map_err(|e| ServiceError::Name {
        name: name.to_string(),
        reason: format!("{e:?}"),
    })
}

/// A node for one process or thread. Signal handling is left to the caller (the CLI), so a
/// library user's own SIGINT handling is not replaced.
pub fn node() -> Result<Node<Ipc>, ServiceError> {
    // iceoryx2 logs a warning on every node when no config file exists; keep its log to errors
    // unless IOX2_LOG_LEVEL says otherwise.
    static LOG: std::sync::Once = std::sync::Once::new();
    LOG.call_once(|| set_log_level_from_env_or(LogLevel::Error));
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| ServiceError::Node(format!("{e:?}")))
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
        .map_err(|e| ServiceError::Open {
            name: name.to_string(),
            reason: format!("{e:?}"),
        })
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
        .map_err(|e| ServiceError::Open {
            name: full,
            reason: format!("{e:?}"),
        })
}

/// A notifier on one of the endpoint's event services.
pub fn notifier(node: &Node<Ipc>, name: &str, wake: Wake) -> Result<Notifier<Ipc>, ServiceError> {
    open_event(node, name, wake)?
        .notifier_builder()
        .create()
        .map_err(|e| ServiceError::Port {
            name: event_name(name, wake),
            port: "notifier",
            reason: format!("{e:?}"),
        })
}

/// A listener on one of the endpoint's event services.
pub fn listener(node: &Node<Ipc>, name: &str, wake: Wake) -> Result<Listener<Ipc>, ServiceError> {
    open_event(node, name, wake)?
        .listener_builder()
        .create()
        .map_err(|e| ServiceError::Port {
            name: event_name(name, wake),
            port: "listener",
            reason: format!("{e:?}"),
        })
}

/// Whether either of the endpoint's shared services (`NAME`, `NAME/wake-server`) still exists in this machine's iceoryx2 namespace. After every server
/// and client of an endpoint has closed cleanly this is `false`: nothing is left behind.
pub fn endpoint_exists(name: &str) -> Result<bool, ServiceError> {
    use iceoryx2::service::Service as _;
    let config = iceoryx2::config::Config::global_config();
    let check = |full: &str, pattern: MessagingPattern| {
        Ipc::does_exist(&service_name(full)?, config, pattern).map_err(|e| ServiceError::Open {
            name: full.to_string(),
            reason: format!("{e:?}"),
        })
    };
    Ok(check(name, MessagingPattern::RequestResponse)?
        || check(&event_name(name, Wake::Server), MessagingPattern::Event)?)
}
