//! The robot-facing client of the graspdb query service: [`QueryClient`] over iceoryx2 shared
//! memory, the endpoint's service definitions that server and client open identically
//! ([`service`]), and the wire types ([`ipc`], defined in `graspdb-schema` and re-exported
//! here so a robot needs only this crate).
//!
//! A robot process links this crate and nothing of the store, the index or the geometry
//! pipeline: its dependencies are `graspdb-schema`, `iceoryx2` and `thiserror`. The server
//! lives in `graspdb-query`, which depends on this crate for [`service`] and [`WaitMode`].

pub mod client;
pub mod ffi;
pub mod service;
pub mod wait;

pub use client::{ClientError, ClientOptions, QueryClient, ReplyView};
pub use graspdb_schema::ipc;
pub use wait::WaitMode;
