//! Shared-memory request and reply types (owned by the query work; see docs/protocol.md).
