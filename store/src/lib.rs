//! The graspdb sled store (in progress).
