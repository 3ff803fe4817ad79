//! Shared helpers of the formats tests: where the real recordings are (see `shared_data`).
#![allow(
    clippy::allow_attributes,
    unused_imports,
    reason = "each formats test uses a different subset of the helpers"
)]

#[path = "../shared_data/mod.rs"]
mod shared_data;

pub use shared_data::{data_dir, read};
