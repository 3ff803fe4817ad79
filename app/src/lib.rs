//! # `imulab_app`
//!
//! The imulab application: one egui code base for the desktop and the browser. Platform code
//! lives in [`platform`], one module per target chosen with `cfg` at module level. glam (f32) is
//! used for rendering only ([`convert`] is the boundary); all maths and data come from
//! `imulab_core` (f64).
//!
//! Embedders construct [`ImulabApp::new`] (native), [`ImulabApp::with_bridge`] (web, keeping a
//! [`bridge::Bridge`] clone for `window.imulab`) or [`ImulabApp::from_parts`] /
//! [`ImulabApp::new_for_tests`] (tests without a creation context).

// No panic on any input: `unwrap` is linted workspace-wide; here also `expect` and `panic!`
// outside tests.
#![cfg_attr(not(test), warn(clippy::expect_used, clippy::panic))]

pub mod app;
pub mod bridge;
pub mod calibrate;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
pub mod convert;
pub mod demo;
pub mod field;
pub mod format;
pub mod guided;
pub mod learn;
pub mod live;
pub mod loaded_recording;
pub mod loader;
pub mod orientation;
pub mod panels;
pub mod platform;
pub mod playback;
pub mod reference;
pub mod render;
pub mod saved_session;
pub mod screen;
pub mod settings;

pub use app::ImulabApp;
