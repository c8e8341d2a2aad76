//! Hand–object contacts (paper §V-B) (in progress).
