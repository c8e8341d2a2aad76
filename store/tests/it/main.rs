//! The store's integration tests, in one binary.

mod common;

mod corruption;
mod generations;
mod keys_order;
mod keys_regressions;
mod roundtrip;
mod schema_version;
