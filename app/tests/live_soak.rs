//! A short soak ("Long runs"; the hour-long one is `examples/soak.rs`, figures in
//! RELIABILITY.md): three simulated minutes of the simulated device, with a garbage line every
//! second, through a live session with small bounds, so that every buffer reaches its bound
//! and the checks see it stay there: history, full-resolution plot trace, decimated overview,
//! console, calibration buffer, cloud, recorder. The orientation stays finite and unit and close
//! to the simulator's truth, the live hard iron close to the true one, the plot's window covered
//! to its start. Time is the simulated clock, never slept.

mod common;

use imulab_app::live::soak::quaternion_ok;
use imulab_app::live::{
    LiveAction, LiveSession, OVERVIEW_MAX_POINTS, PipelineOptions, SimDevice, SimDeviceConfig,
};

const RATE_HZ: f64 = 200.0;
const FRAME_SECS: f64 = 0.1;
const MINUTES: u32 = 3;

/// The simulated device's bytes with a line it does not understand once a second.
fn with_garbage() -> impl FnMut(Vec<u8>, f64) -> Vec<u8> {
    let mut last_second = -1_i64;
    move |mut bytes, now_secs| {
        let second = now_secs.floor() as i64;
        if second != last_second {
            last_second = second;
            bytes.extend_from_slice(
                format!("debug: tick {second} {}\n", "x".repeat(300)).as_bytes(),
            );
        }
        bytes
    }
}

#[test]
fn three_simulated_minutes_stay_within_every_bound() {
    let options = PipelineOptions {
        history_secs: 20.0,
        trace_points: 2000,
        console_lines: 50,
        ..PipelineOptions::default()
    };
    let source = common::TamperedSim {
        inner: SimDevice::new(&SimDeviceConfig {
            rate_hz: RATE_HZ,
            ..SimDeviceConfig::default()
        }),
        name: None,
        tamper: with_garbage(),
    };
    let mut session = LiveSession::with_options(Box::new(source), &options);
    session.handle(&LiveAction::StartRecording);
    let truth_hard_iron = SimDeviceConfig::default().hard_iron_ut;
    let mut now = 0.0;
    let frames_per_minute = (60.0 / FRAME_SECS).round() as u32;
    let mut sizes_by_minute = Vec::new();
    for minute in 1..=MINUTES {
        for _ in 0..frames_per_minute {
            now += FRAME_SECS;
            session.step(now);
            let q = session.earth_from_body();
            assert!(quaternion_ok(&q), "t={now:.1} s: {:?}", q.coords);
        }
        let sizes = session.buffer_sizes();
        println!("minute {minute}: {sizes:?}");
        let over = sizes.check(session.pipeline().options());
        assert!(over.is_empty(), "minute {minute}: {over:?}");
        sizes_by_minute.push(sizes);
    }
    let last = sizes_by_minute.last().copied().expect("three minutes");
    let n = last.samples_total;
    // The device's clock starts at its first poll, one frame in.
    let expected = RATE_HZ * (f64::from(MINUTES) * 60.0 - FRAME_SECS);
    assert!(
        (n as f64 - expected).abs() <= 3.0,
        "{n} samples, expected ≈ {expected}"
    );
    // Every bounded buffer is at its bound, not just under it.
    let (h_len, h_capacity, h_cap) = last.history;
    assert!(
        (3900..=4100).contains(&h_cap),
        "history cap {h_cap} for 20 s at 200 Hz"
    );
    assert_eq!(h_len, h_cap);
    assert!(
        h_capacity <= h_cap + h_cap / 16 + 1024,
        "history capacity {h_capacity}"
    );
    assert_eq!(last.trace.0, 2000);
    assert_eq!(last.console.0, 50);
    assert!(last.console.1 <= imulab_app::live::CONSOLE_LINE_MAX_CHARS + 1);
    assert_eq!(last.calibration_points, options.buffer.capacity);
    assert_eq!(last.cloud_points, last.calibration_points);
    // The recording keeps everything (it is far below its cap here).
    assert_eq!(last.recorder, usize::try_from(n).ok());
    // 36,000 points halved into at most 8192: a stride of 8, every point kept evenly.
    let (overview_len, stride) = last.overview;
    assert!(overview_len <= OVERVIEW_MAX_POINTS);
    assert_eq!(stride, 8);
    assert_eq!(overview_len as u64, n.div_ceil(stride));
    // Flat: from minute 2 to 3 nothing but the recording and the overview grew.
    let before = sizes_by_minute[1];
    assert_eq!(before.history.0, last.history.0);
    assert_eq!(before.history.1, last.history.1);
    assert_eq!(before.trace, last.trace);
    assert_eq!(before.console.0, last.console.0);

    // The orientation against the simulator's truth, the calibration against the true hard iron.
    let latest = session.pipeline().latest().expect("a sample");
    let sim = session.source().as_sim().expect("the simulated device");
    let truth = sim.truth_at(latest.sample.time_secs).expect("truth");
    let error_deg = latest.earth_from_body.angle_to(&truth).to_degrees();
    assert!(error_deg < 3.0, "orientation {error_deg:.2}° off the truth");
    let cal = session.pipeline().live_calibration().expect("a live fit");
    let off = (cal.hard_iron - truth_hard_iron).norm();
    assert!(off < 1.5, "live hard iron {off:.2} µT off the truth");
    assert!(cal.fit_error_percent.is_finite() && cal.fit_error_percent < 5.0);

    // A 60-s plot window at 200 Hz reaches past the 10 s kept at full resolution: the overview
    // covers the rest, at its stride.
    let points = session.pipeline().plot_trace(60.0);
    let oldest = points.first().expect("points").time_secs;
    assert!(
        (-60.0..=-59.0).contains(&oldest),
        "oldest plotted {oldest:.2} s"
    );
    assert!(points.windows(2).all(|w| w[0].time_secs < w[1].time_secs));
    let full_res = points.iter().filter(|p| p.time_secs > -9.9).count();
    assert!(
        (1970..=2000).contains(&full_res),
        "{full_res} points in the last 9.9 s"
    );
    let coarse = points.len() - full_res;
    let expected_coarse = 50.0 * RATE_HZ / stride as f64;
    assert!(
        (coarse as f64 - expected_coarse).abs() <= 30.0,
        "{coarse} overview points, expected ≈ {expected_coarse}"
    );
    // The default window (10 s) is the trace alone.
    assert!(session.pipeline().plot_trace(9.0).len() <= 2000);
}
