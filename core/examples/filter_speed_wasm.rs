//! Filter throughput in WebAssembly, timed from JavaScript: the same workload as
//! `core/benches/filters.rs` (100,000 simulated samples, 100 Hz, gyro bias, earth field), each
//! filter of the registry fed sample by sample through `&mut dyn OrientationFilter` as the app
//! does. Built as a bare `cdylib` (no wasm-bindgen, no imports); `benches/wasm_speed/run.mjs`
//! loads it under node and times [`run`] with `performance.now()`.
//!
//! ```text
//! cargo build --release --target wasm32-unknown-unknown -p imulab_core --example filter_speed_wasm
//! node benches/wasm_speed/run.mjs
//! ```
//! Natively the file builds too (as a shared library nobody loads); only its exports matter.

#![expect(
    unsafe_code,
    reason = "`#[unsafe(no_mangle)]` is the only way to export a function from a bare wasm \
              module; the exported functions themselves are safe Rust"
)]

use imulab_core::filter::{FILTERS, OrientationFilter, build_filter};
use imulab_core::sim::workload::{FilterInput, speed_workload};
use std::sync::OnceLock;

/// Samples per pass, as in `core/benches/filters.rs`.
const SAMPLES: usize = 100_000;

fn inputs() -> &'static [FilterInput] {
    static INPUTS: OnceLock<Vec<FilterInput>> = OnceLock::new();
    INPUTS.get_or_init(|| {
        speed_workload(SAMPLES)
            .map(|w| w.inputs)
            .unwrap_or_default()
    })
}

/// Simulate the input (call once before timing); returns the number of samples per pass.
#[unsafe(no_mangle)]
pub extern "C" fn prepare() -> u32 {
    inputs().len() as u32
}

/// Number of filters in the registry.
#[unsafe(no_mangle)]
pub extern "C" fn filter_count() -> u32 {
    FILTERS.len() as u32
}

/// Address of filter `index`'s name in linear memory (UTF-8, [`filter_name_len`] bytes).
#[unsafe(no_mangle)]
pub extern "C" fn filter_name_ptr(index: u32) -> usize {
    FILTERS
        .get(index as usize)
        .map_or(0, |s| s.name.as_ptr() as usize)
}

/// Length of filter `index`'s name, bytes.
#[unsafe(no_mangle)]
pub extern "C" fn filter_name_len(index: u32) -> u32 {
    FILTERS
        .get(index as usize)
        .map_or(0, |s| s.name.len() as u32)
}

/// Whether filter `index` can use a magnetometer (so that a 9D and a 6D run differ).
#[unsafe(no_mangle)]
pub extern "C" fn filter_mag_optional(index: u32) -> u32 {
    FILTERS
        .get(index as usize)
        .map_or(0, |s| u32::from(s.needs.mag_optional))
}

/// Run filter `index` (`use_mag` 0 or 1) over the input `passes` times, each pass from a reset,
/// through `&mut dyn OrientationFilter`. Returns the final quaternion's `w` (so that nothing is
/// optimised away), NaN for an unknown index.
#[unsafe(no_mangle)]
pub extern "C" fn run(index: u32, use_mag: u32, passes: u32) -> f64 {
    let Some(spec) = FILTERS.get(index as usize) else {
        return f64::NAN;
    };
    let Ok(mut boxed) = build_filter(spec.name, use_mag != 0) else {
        return f64::NAN;
    };
    let filter: &mut dyn OrientationFilter = &mut *boxed;
    let inputs = inputs();
    let mut w = 0.0;
    for _ in 0..passes {
        filter.reset();
        for i in inputs {
            filter.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
        }
        w += filter.earth_from_body().w;
    }
    w
}
