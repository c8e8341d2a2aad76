//! The client library: `QueryClient::connect(service)`, then `query(&request)`, which returns a
//! view borrowing the reply in shared memory (no copy).
//!
//! Reconnection: when a request finds no server, times out, or a port fails, the client drops
//! its ports, reclaims dead nodes' resources and reopens the service, then (for "no server")
//! retries once. So a client outlives server restarts without the caller doing anything;
//! a query issued while no server runs fails with [`ClientError::NoServer`] quickly.

use crate::service::{self, Ipc, ServiceError, Wake};
use crate::wait::SPINS_BEFORE_YIELD;
use crate::WaitMode;
use graspdb_schema::ipc::{QueryReply, QueryRequest, FLAG_NOTIFY_REPLY};
use iceoryx2::node::Node;
use iceoryx2::port::client::Client;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::response::Response;
use std::marker::PhantomData;
use std::time::{Duration, Instant};

/// Client settings.
#[derive(Debug, Clone)]
pub struct ClientOptions {
    pub wait: WaitMode,
    /// In hybrid mode, how long to spin for the reply before blocking; in spin mode, how long
    /// to spin before waking the server once (it may have gone to sleep).
    pub hybrid_spin: Duration,
    /// In spin and hybrid mode, a request sent longer than this after the client's previous
    /// reply wakes the server at once instead of after the spin: a hybrid server may have gone
    /// to sleep meanwhile (it spins `ServerOptions::hybrid_spin` in `graspdb-query` after its last request).
    /// Keep it below the server's spin; back-to-back requests then cost no syscall.
    pub server_awake: Duration,
    /// Give up on one reply after this long.
    pub timeout: Duration,
}

impl Default for ClientOptions {
    fn default() -> Self {
        ClientOptions {
            wait: WaitMode::Spin,
            hybrid_spin: Duration::from_micros(20),
            server_awake: Duration::from_micros(250),
            timeout: Duration::from_secs(1),
        }
    }
}

/// A query that could not be completed. A request the server refused is not an error here:
/// it is a reply with a non-ok status.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    #[error(transparent)]
    Service(#[from] ServiceError),
    #[error("no query server is running on `{0}`")]
    NoServer(String),
    #[error("no reply from `{service}` within {timeout:?}")]
    Timeout { service: String, timeout: Duration },
    #[error("iceoryx2 {op} failed on `{service}`: {reason}")]
    Ipc {
        service: String,
        op: &'static str,
        reason: String,
    },
}

struct Ports {
    // Drop order: ports, then the service.
    client: Client<Ipc, QueryRequest, (), QueryReply, ()>,
    wake_server: Notifier<Ipc>,
    wake_me: Listener<Ipc>,
    _service: service::QueryService,
}

/// A connection to a query endpoint. One request in flight at a time (`query` takes `&mut`).
pub struct QueryClient {
    name: String,
    options: ClientOptions,
    ports: Option<Ports>,
    /// When the last reply arrived (hybrid mode's "is the server still awake" guess).
    last_reply: std::cell::Cell<Option<Instant>>,
    /// Times the ports were reopened after the first connect.
    reconnects: u64,
    node: Node<Ipc>,
}

/// A reply in shared memory, borrowed until dropped.
pub struct ReplyView<'c> {
    response: Response<Ipc, QueryReply, ()>,
    _client: PhantomData<&'c mut QueryClient>,
}

impl std::ops::Deref for ReplyView<'_> {
    type Target = QueryReply;
    fn deref(&self) -> &QueryReply {
        self.response.payload()
    }
}

impl QueryClient {
    /// Connects with the default options (spin wait, 1 s timeout).
    pub fn connect(service: &str) -> Result<QueryClient, ClientError> {
        Self::connect_with(service, ClientOptions::default())
    }

    /// Connects with the given options. Succeeds even when no server runs yet.
    pub fn connect_with(service: &str, options: ClientOptions) -> Result<QueryClient, ClientError> {
        let node = service::node()?;
        let mut c = QueryClient {
            name: service.to_string(),
            options,
            ports: None,
            last_reply: std::cell::Cell::new(None),
            reconnects: 0,
            node,
        };
        c.open()?;
        c.reconnects = 0;
        Ok(c)
    }

    pub fn service(&self) -> &str {
        &self.name
    }

    /// How many times the client reopened its ports (no server, a timeout or a port failure)
    /// since it connected.
    pub fn reconnects(&self) -> u64 {
        self.reconnects
    }

    fn open(&mut self) -> Result<(), ClientError> {
        self.ports = None;
        self.reconnects += 1;
        // No dead-node cleanup here (it can wait without bound on a killed peer's debris, see
        // `service::config`; the server reclaims dead nodes). Debris on the way to the
        // endpoint's services is swept, within a bound.
        service::sweep_abandoned_segments_waiting(&service::config());
        let svc = service::open_query_service(&self.node, &self.name)?;
        let client = svc
            .client_builder()
            .max_active_requests(service::MAX_ACTIVE_REQUESTS_PER_CLIENT)
            .create()
            .map_err(|e| ServiceError::port(&self.name, "client", e))?;
        let wake_server = service::notifier(&self.node, &self.name, Wake::Server)?;
        // This client's own reply event: the server wakes exactly the client it answered.
        let wake_me = service::listener(&self.node, &self.name, Wake::Client(client.id().value()))?;
        self.ports = Some(Ports {
            client,
            wake_server,
            wake_me,
            _service: svc,
        });
        Ok(())
    }

    fn ipc(&self, op: &'static str, e: impl std::fmt::Debug) -> ClientError {
        ClientError::Ipc {
            service: self.name.clone(),
            op,
            reason: format!("{e:?}"),
        }
    }

    /// Sends `request` and waits for its reply (at most `options.timeout`).
    pub fn query(&mut self, request: &QueryRequest) -> Result<ReplyView<'_>, ClientError> {
        if self.ports.is_none() {
            self.open()?;
        }
        let mut response = self.attempt_or_reset(request)?;
        if response.is_none() {
            // A restarted server is a new port (the new server reclaims the dead one).
            self.open()?;
            response = self.attempt_or_reset(request)?;
        }
        match response {
            Some(response) => Ok(ReplyView {
                response,
                _client: PhantomData,
            }),
            None => Err(ClientError::NoServer(self.name.clone())),
        }
    }

    fn attempt_or_reset(
        &mut self,
        request: &QueryRequest,
    ) -> Result<Option<Response<Ipc, QueryReply, ()>>, ClientError> {
        let r = self.attempt(request);
        if r.is_err() {
            // Timeouts and port failures: start afresh on the next query.
            self.ports = None;
        }
        r
    }

    fn attempt(
        &self,
        request: &QueryRequest,
    ) -> Result<Option<Response<Ipc, QueryReply, ()>>, ClientError> {
        let Some(ports) = &self.ports else {
            return Ok(None);
        };
        let blocking = self.options.wait != WaitMode::Spin;
        let mut req = *request;
        if blocking {
            req.flags |= FLAG_NOTIFY_REPLY;
        }
        let loan = ports
            .client
            .loan_uninit()
            .map_err(|e| self.ipc("loan request", e))?;
        let pending = loan
            .write_payload(req)
            .send()
            .map_err(|e| self.ipc("send request", e))?;
        if pending.number_of_server_connections() == 0 {
            return Ok(None);
        }
        // A block client wakes the server at once; a spin or hybrid client when the server may
        // have gone to sleep since its last reply (a hybrid or block server), else only when
        // its spin phase ends without a reply (a server that is awake needs no syscall).
        let mut woke_server = false;
        let server_may_sleep = self.options.wait != WaitMode::Block
            && self
                .last_reply
                .get()
                .is_none_or(|t| t.elapsed() > self.options.server_awake);
        if self.options.wait == WaitMode::Block || server_may_sleep {
            let _ = ports.wake_server.notify();
            woke_server = true;
        }
        let start = Instant::now();
        let mut spins: u32 = 0;
        loop {
            match pending.receive() {
                Ok(Some(response)) => {
                    self.last_reply.set(Some(Instant::now()));
                    return Ok(Some(response));
                }
                Ok(None) => {}
                Err(e) => return Err(self.ipc("receive reply", e)),
            }
            spins = spins.wrapping_add(1);
            let elapsed = start.elapsed();
            if elapsed > self.options.timeout {
                return Err(ClientError::Timeout {
                    service: self.name.clone(),
                    timeout: self.options.timeout,
                });
            }
            let block = match self.options.wait {
                WaitMode::Spin => false,
                WaitMode::Block => true,
                WaitMode::Hybrid => elapsed > self.options.hybrid_spin,
            };
            if !woke_server && (block || elapsed > self.options.hybrid_spin) {
                // A spinning client waits on: the server may have fallen asleep just after
                // this client's last check.
                let _ = ports.wake_server.notify();
                woke_server = true;
            }
            if block {
                let left = self.options.timeout.saturating_sub(elapsed);
                let _ = ports
                    .wake_me
                    .timed_wait(|_| {}, left.min(Duration::from_millis(10)));
            } else if self.options.wait == WaitMode::Hybrid || spins > SPINS_BEFORE_YIELD {
                // More spinners than cores: give the core away between polls, or a spinner
                // holds it for a whole time slice (crate::wait::Backoff).
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
            // `is_connected` turns false as soon as the server drops the request, which it
            // does right after sending the reply: so a reply may have arrived between the
            // `receive` above and this check. Only a disconnect seen *before* a last empty
            // `receive` means no reply is coming (checking after would take a reply in flight
            // for a dead server: a reconnect and a resend, or a `NoServer` error).
            if spins.is_multiple_of(1024) && !pending.is_connected() {
                return match pending.receive() {
                    Ok(Some(response)) => {
                        self.last_reply.set(Some(Instant::now()));
                        Ok(Some(response))
                    }
                    Ok(None) => Ok(None),
                    Err(e) => Err(self.ipc("receive reply", e)),
                };
            }
        }
    }
}
