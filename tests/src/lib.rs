//! Shared helpers for imulab's cross-crate tests.
