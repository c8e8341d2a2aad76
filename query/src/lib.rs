//! graspdb's query side: the in-memory grasp index of a store generation, the iceoryx2
//! request-response server, the latency bench and a Unix-domain-socket baseline.
//!
//! `query` depends on `schema`, `store` and `client` (the client library and the service
//! definitions it shares with the server), never on `builder`.

pub mod answer;
pub mod bench;
pub mod index;
pub mod owner;
pub mod server;
pub mod shutdown;
pub mod source;
pub mod uds;

pub use index::{GraspIndex, IndexError, IndexInput, Query};
pub use server::{QueryServer, ServerError, ServerOptions};
