//! The browser entry of imulab (wasm32 only; on native this library is empty and the crate only
//! holds the `imulab-serve` static file server).
//!
//! On load (`#[wasm_bindgen(start)]`) it
//! - installs a panic hook that shows a readable error over the canvas (`#imulab-error`),
//! - starts `eframe::WebRunner` (glow, 24-bit depth buffer) on `#imulab-canvas` with
//!   `imulab_app::ImulabApp` connected through an `imulab_app::bridge::Bridge`,
//! - exposes `window.imulab` (see below),
//! - listens to the hidden file picker `#imulab-file-input`,
//! - fetches and loads the recording named by the `?data=URL` query parameter.
//!
//! `window.imulab`:
//! - `status()` → the app's `bridge::Status` as a plain object (same field names),
//! - `loadBytes(name, bytes)` → loads a recording (`Uint8Array` or `ArrayBuffer`) as if dropped,
//! - `loadReference(name, bytes)` → a reference orientation (BROAD's truth, an orientation CSV)
//!   beside the loaded recording; `status().reference` has `{name, rows, samples, frame, rmse:
//!   [{filter, six_d, samples, total_deg, heading_deg, inclination_deg}]}`,
//! - `play()`, `pause()`, `seek(seconds)`, `setSpeed(factor)` → playback commands,
//! - `setMode(name)` → shows the mode `"Orientation"`, `"Calibrate"` or `"Learn"`,
//! - `startRecording()`, `stopRecording()` → record the live source (stop downloads the CSV;
//!   while it runs the recording is journaled to `IndexedDB`, `status().live.journal_samples`),
//! - `restore()`, `discardRestore()` → answer the restore prompt for an unfinished recording of
//!   an earlier page (`status().restore`: `{state, source, samples, duration_secs,
//!   started_unix_ms, name, message}`),
//! - `layoutReport()` → the last `bridge::LayoutReport` (`{frame, window, screen, panels,
//!   problems: [{what, rect}]}`, `null` before the first) and asks for one of the next frame,
//! - `openFile()` → opens the file picker (must be called from a user gesture),
//! - `benchParse(bytes)` → `{rows, bytes, iterations, median_ms, best_ms, rows_per_sec,
//!   best_rows_per_sec}`: times `imulab_core::formats::parse_bytes` in the browser,
//! - `benchRefit()` → `{readings, iterations, median_ms, best_ms, mean_ms, hard_iron_ut,
//!   true_hard_iron_ut, field_strength_ut}`: times the live calibration's push + refit,
//! - `frames()` → frames egui has drawn, `firstFrameMs()` → `performance.now()` at the end of
//!   the first frame (ms since navigation start) or `null`,
//! - `version` → the crate version.

// The workspace denies `unsafe`; this crate forbids it outright (only the GL module of the app
// may opt in, see the workspace Cargo.toml).
#![forbid(unsafe_code)]

#[cfg(target_arch = "wasm32")]
mod api;
#[cfg(target_arch = "wasm32")]
mod entry;
#[cfg(target_arch = "wasm32")]
mod loading;
#[cfg(target_arch = "wasm32")]
mod page;
