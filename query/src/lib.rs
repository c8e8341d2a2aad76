//! The graspdb in-memory grasp index and iceoryx2 query service (in progress).
