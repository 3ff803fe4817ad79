//! # imulab_app
//!
//! The imulab application: one egui code base for the desktop and the browser. Platform code
//! lives in [`platform`], one module per target chosen with `cfg` at module level. glam (f32) is
//! used for rendering only; all maths and data come from `imulab_core` (f64).

pub mod app;
pub mod bridge;
pub mod platform;
pub mod render;

pub use app::ImulabApp;
