//! Filter throughput natively, by the method of `benches/wasm_speed/run.mjs`: the
//! workload of `core/benches/filters.rs` (100,000 simulated samples, 100 Hz), fed sample by
//! sample through `&mut dyn OrientationFilter`, timed in short chunks whose fastest is reported
//! (on a shared machine the fastest chunk is the one no other process interrupted), beside the
//! median.
//!
//! ```text
//! cargo run --release -p imulab_core --example filter_speed -- [--filter NAME]... [--chunk N]
//!     [--runs R] [--no-accel] [--no-mag] [--demo]
//! ```
//! `--demo`: the workload of the browser's `window.imulab.benchFilters()` instead (the
//! simulator's demo recording, 60 s at 100 Hz, its magnetometer corrected with the true calibration), for
//! a like-for-like browser/native ratio.
//! `NAME` is a registry name (`imulab`) or a mode (`imulab_6d`); `--chunk` samples per timed
//! chunk (default 10,000), `--runs` chunks timed per filter (default 300). `--no-accel` and
//! `--no-mag` drop those readings from the input (a filter's stages timed by difference: gyro
//! only is the prediction and input screening, + accelerometer its update, + magnetometer).

use imulab_core::filter::{OrientationFilter, build_filter};
use imulab_core::sim::workload::{demo_workload, speed_workload, timed_variants};
use std::hint::black_box;
use std::time::Instant;

const SAMPLES: usize = 100_000;

fn main() {
    let mut only = Vec::new();
    let mut chunk = 10_000_usize;
    let mut runs = 300_usize;
    let (mut no_accel, mut no_mag, mut demo) = (false, false, false);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_default();
        match a.as_str() {
            "--filter" => only.push(value()),
            "--chunk" => chunk = value().parse().unwrap_or(chunk).max(1),
            "--runs" => runs = value().parse().unwrap_or(runs).max(1),
            "--no-accel" => no_accel = true,
            "--no-mag" => no_mag = true,
            "--demo" => demo = true,
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    let workload = if demo {
        demo_workload()
    } else {
        speed_workload(SAMPLES)
    };
    let mut inputs = workload
        .expect("the benchmark's simulator configs are valid")
        .inputs;
    for input in &mut inputs {
        if no_accel {
            input.accel_m_per_s2 = None;
        }
        if no_mag {
            input.mag_ut = None;
        }
    }
    let chunk = chunk.min(inputs.len());
    for v in timed_variants() {
        let label = v.label.as_str();
        if !only.is_empty() && !only.iter().any(|o| *o == v.name || *o == label) {
            continue;
        }
        let mut boxed = build_filter(v.name, v.use_mag).expect("registry filters build");
        let filter: &mut dyn OrientationFilter = &mut *boxed;
        for i in &inputs {
            filter.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
        }
        let mut times = Vec::with_capacity(runs);
        let mut start = 0;
        for _ in 0..runs {
            if start + chunk > inputs.len() {
                start = 0;
                filter.reset();
            }
            let part = black_box(&inputs[start..start + chunk]);
            let t0 = Instant::now();
            for i in part {
                filter.update(i.dt_secs, i.gyro_rad_per_s, i.accel_m_per_s2, i.mag_ut);
            }
            times.push(t0.elapsed().as_secs_f64() * 1e9 / chunk as f64);
            black_box(filter.earth_from_body());
            start += chunk;
        }
        times.sort_by(f64::total_cmp);
        let best = times[0];
        let median = times[times.len() / 2];
        println!(
            "{label:12} best {best:7.1} ns/sample {:6.2} M/s   median {median:7.1} ns/sample {:6.2} M/s",
            1e3 / best,
            1e3 / median
        );
    }
}
