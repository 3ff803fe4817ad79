//! Filter throughput natively, by the method of `benches/wasm_speed/run.mjs` (issue 6): the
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
//! simulator's demo recording, 50 Hz, its magnetometer corrected with the true calibration), for
//! a like-for-like browser/native ratio.
//! `NAME` is a registry name (`imulab`) or a mode (`imulab_6d`); `--chunk` samples per timed
//! chunk (default 10,000), `--runs` chunks timed per filter (default 300). `--no-accel` and
//! `--no-mag` drop those readings from the input (a filter's stages timed by difference: gyro
//! only is the prediction and input screening, + accelerometer its update, + magnetometer).

use imulab_core::filter::{FILTERS, OrientationFilter, build_filter};
use imulab_core::sim::{SimConfig, simulate};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

const SAMPLES: usize = 100_000;

type Input = (
    f64,
    Vector3<f64>,
    Option<Vector3<f64>>,
    Option<Vector3<f64>>,
);

fn inputs() -> Vec<Input> {
    let config = SimConfig {
        duration_secs: SAMPLES as f64 / 100.0,
        gyro_bias_rad_per_s: Vector3::new(0.01, -0.02, 0.015),
        ..SimConfig::default()
    };
    let out = simulate(&config).expect("the benchmark's simulator config is valid");
    let mut prev = None;
    out.samples
        .iter()
        .map(|s| {
            let dt = prev.map_or(0.0, |t| s.time_secs - t);
            prev = Some(s.time_secs);
            (
                dt,
                s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros),
                s.accel_m_per_s2,
                s.mag_ut,
            )
        })
        .collect()
}

/// The browser benchmark's input (`web/src/api.rs`, `bench_filters`).
fn demo_inputs() -> Vec<Input> {
    let out = simulate(&imulab_core::sim::demo_config()).expect("the demo config is valid");
    let (hard, soft) = (out.truth.hard_iron_ut, out.truth.soft_iron);
    out.samples
        .windows(2)
        .map(|w| {
            (
                w[1].time_secs - w[0].time_secs,
                w[1].gyro_rad_per_s.unwrap_or_default(),
                w[1].accel_m_per_s2,
                w[1].mag_ut.map(|m| soft * (m - hard)),
            )
        })
        .collect()
}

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
    let mut inputs = if demo { demo_inputs() } else { inputs() };
    for (_, _, a, m) in &mut inputs {
        if no_accel {
            *a = None;
        }
        if no_mag {
            *m = None;
        }
    }
    let chunk = chunk.min(inputs.len());
    for spec in FILTERS {
        let modes: &[bool] = if spec.needs.mag_optional {
            &[true, false]
        } else {
            &[true]
        };
        for &use_mag in modes {
            let label = match (spec.needs.mag_optional, use_mag) {
                (true, true) => format!("{}_9d", spec.name),
                (true, false) => format!("{}_6d", spec.name),
                _ => spec.name.to_owned(),
            };
            if !only.is_empty() && !only.iter().any(|o| *o == spec.name || *o == label) {
                continue;
            }
            let mut boxed = build_filter(spec.name, use_mag).expect("registry filters build");
            let filter: &mut dyn OrientationFilter = &mut *boxed;
            for &(dt, g, a, m) in &inputs {
                filter.update(dt, g, a, m);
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
                for &(dt, g, a, m) in part {
                    filter.update(dt, g, a, m);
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
}
