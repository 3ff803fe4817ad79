//! # `imulab_core`
//!
//! The maths and data of imulab: orientation representations, sensor-fusion filters,
//! magnetometer calibration and recording formats. Pure Rust, no UI, no platform code, no clock
//! and no filesystem: everything takes bytes or numbers and returns numbers. It builds for
//! `wasm32-unknown-unknown` and native alike.
//!
//! ## Conventions (every module follows them; tests in `tests/conventions.rs` check them)
//!
//! - **Quaternions are Hamilton quaternions** (`i² = j² = k² = ijk = −1`), written **scalar
//!   first** `[w, x, y, z]` in every external form (files, JSON, CLI, UI). nalgebra stores
//!   `[x, y, z, w]` internally: cross that boundary only through [`rotation::quat_from_wxyz`] and
//!   [`rotation::quat_to_wxyz`].
//! - **A rotation is named for what it maps.** `earth_from_body * v_body = v_earth`: the
//!   quaternion or matrix `earth_from_body` takes a vector's body-frame coordinates to its
//!   earth-frame coordinates. Its inverse (transpose) is `body_from_earth`. Rotations are
//!   *active* on coordinates: `earth_from_body` is the rotation that turns the earth axes onto the
//!   body axes, expressed in the earth frame.
//! - **Earth frames are spelled out**: NED (x North, y East, z Down), ENU (x East, y North, z Up),
//!   NWU (x North, y West, z Up). The default is NED.
//! - **Body frame**: the sensor's own x, y, z axes as printed on the board; accelerometer,
//!   gyroscope and magnetometer are assumed aligned unless a remap is given.
//! - **Units**: SI and radians inside, with the unit in the name: `time_secs`, `dt_secs`,
//!   `gyro_rad_per_s`, `accel_m_per_s2`, `mag_ut` (micro-tesla), `rate_hz`. Degrees, g and gauss
//!   appear only at the edges (file formats, CLI, UI).
//! - **The accelerometer measures specific force**: at rest it reads `+1 g` *up*, i.e. an
//!   accelerometer lying flat reads `z ≈ +9.81 m/s²` when its z axis points up.
//! - **Errors** are `thiserror` enums with named fields. No function panics on any user input.

// The workspace denies `unsafe`; this crate forbids it outright (only the GL module of the app
// may opt in, see the workspace Cargo.toml).
#![forbid(unsafe_code)]
// No panic on any input: `unwrap` is linted workspace-wide; here also `expect` and
// `panic!` outside tests, so each one left is an `#[expect]` with its reason.
#![cfg_attr(not(test), warn(clippy::expect_used, clippy::panic))]

pub mod calibration;
pub mod filter;
pub mod formats;
pub mod geomag;
pub mod rotation;
pub mod sim;

/// Standard gravity in m/s² (the conventional value used to convert `g` to SI).
pub const STANDARD_GRAVITY_M_PER_S2: f64 = 9.806_65;
