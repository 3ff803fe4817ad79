//! Shared helpers for imulab's cross-crate tests.

// The workspace denies `unsafe`; this crate forbids it outright (only the GL module of the app
// may opt in, see the workspace Cargo.toml).
#![forbid(unsafe_code)]
