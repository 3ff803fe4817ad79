//! The offline smoother over a recording held compactly (readings in `f32`, orientations in
//! `f32`: what `imulab fuse --offline` holds) against the same smoother over the exact
//! samples: the rounding of 16-bit-class sensor data to 24 bits must not move the result.

use imulab_core::filter::{
    COMPACT_ORIENTATION_BYTES, COMPACT_SAMPLE_BYTES, CompactOrientations, CompactRecording,
    OrientationStore, offline,
};
use imulab_core::sim::{SimConfig, simulate};

/// The largest angle between the compact and the exact smoothing of a 60 s simulated
/// recording at 200 Hz (default motion, noise and disturbances), radians.
fn largest_difference_rad(name: &str, use_mag: bool, seed: u64) -> f64 {
    let out = simulate(&SimConfig {
        duration_secs: 60.0,
        rate_hz: 200.0,
        seed,
        ..SimConfig::default()
    })
    .expect("simulates");
    let exact = offline::smooth(name, use_mag, &out.samples).expect("smooths");
    let mut compact = CompactRecording::new();
    for s in &out.samples {
        compact.push(s);
    }
    let mut result = CompactOrientations::new(out.samples.len());
    offline::smooth_into(name, use_mag, &compact, &[], &mut result).expect("smooths");
    exact
        .iter()
        .enumerate()
        .map(|(k, q)| q.angle_to(&result.orientation(k)))
        .fold(0.0, f64::max)
}

#[test]
fn compact_smoothing_agrees_with_the_exact_one_to_a_ten_thousandth_of_a_degree() {
    for seed in [1, 2] {
        for (name, use_mag) in [("imulab", true), ("imulab", false), ("mahony", true)] {
            let d = largest_difference_rad(name, use_mag, seed).to_degrees();
            assert!(d < 1e-4, "{name} 9D={use_mag} seed {seed}: {d:.2e}°");
        }
    }
}

/// A compactly held sample and its result fit in the 64 bytes `imulab fuse --offline` may
/// spend on each (checked when the crate compiles).
const _: () = assert!(COMPACT_SAMPLE_BYTES + COMPACT_ORIENTATION_BYTES <= 64);
