//! The live pipeline's cost per sample: a 1 kHz `MotionCal` `Raw:` stream from the simulated
//! device, fed in frames of 1/60 s as the app does (parse, Mahony with the calibration in
//! force, the live calibration buffer and its refits every 100 magnetometer readings).
//!
//! Run: `cargo bench -p imulab_app --bench live_pipeline`. The figure to read is the time per
//! frame of a 1 kHz stream (about 17 lines): the share of a 16.7 ms frame the pipeline takes.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imulab_app::live::{
    LivePipeline, LiveSource as _, PipelineOptions, SimDevice, SimDeviceConfig,
};

const RATE_HZ: f64 = 1000.0;
const SECONDS: f64 = 20.0;
const FRAME_SECS: f64 = 1.0 / 60.0;

/// 20 s of the simulated device at 1 kHz, as the bytes of each 1/60 s frame.
fn frames() -> Vec<Vec<u8>> {
    let mut sim = SimDevice::new(&SimDeviceConfig {
        rate_hz: RATE_HZ,
        ..SimDeviceConfig::default()
    });
    let n = (SECONDS / FRAME_SECS).round() as usize;
    (1..=n).map(|k| sim.poll(k as f64 * FRAME_SECS)).collect()
}

#[expect(
    clippy::naive_bytecount,
    reason = "counting a few hundred kilobytes once, outside the measurement: no crate for it"
)]
fn bench(c: &mut Criterion) {
    let frames = frames();
    let lines: usize = frames
        .iter()
        .map(|f| f.iter().filter(|&&b| b == b'\n').count())
        .sum();
    let mut group = c.benchmark_group("live_pipeline");
    group.sample_size(10);
    group.throughput(Throughput::Elements(lines as u64));
    group.bench_function("raw_1khz_20s_in_60hz_frames", |b| {
        b.iter(|| {
            let mut pipeline = LivePipeline::new(PipelineOptions {
                assumed_rate_hz: Some(RATE_HZ),
                ..PipelineOptions::default()
            });
            for (k, frame) in frames.iter().enumerate() {
                pipeline.feed(black_box(frame), k as f64 * FRAME_SECS);
            }
            black_box(pipeline.samples_total())
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
