//! Store keys (owned by the store work; see ARCHITECTURE.md for the trees).
