//! graspdb's query side: the in-memory grasp index of a store generation, the iceoryx2
//! request-response server and its client library, and a Unix-domain-socket baseline.
//!
//! `query` depends on `schema` and `store`, never on `builder`.

pub mod answer;
pub mod bench;
pub mod client;
pub mod index;
pub mod server;
pub mod service;
pub mod shutdown;
pub mod source;
pub mod uds;

pub use client::{ClientError, ClientOptions, QueryClient, ReplyView};
pub use index::{GraspIndex, IndexError, IndexInput, Query};
pub use server::{QueryServer, ServerError, ServerOptions, WaitMode};
