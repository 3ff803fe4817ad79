//! Orientation filters (issue 6 grows this into the full family).
