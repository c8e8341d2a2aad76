//! The application layer's integration tests, in one binary.

mod build_common;

mod build_checkpoint;
mod build_driver;
mod build_kill9;
