//! Live line protocols and faults through the app's pipeline: x-IMU3 ASCII messages and
//! Adafruit AHRS lines (device orientations shown, not fused; what wins in mixed streams), the
//! console, a wrong baud rate (bytes from an exact UART re-sampling of real `Raw:` lines) and
//! recovery once the rate is right, partial and very long lines. Time is driven through the
//! API, never slept.

use std::fmt::Write as _;

use imulab_app::live::{
    DEVICE_ORIENTATION_HOLD_SECS, LivePipeline, LiveSession, LiveSource, PARTIAL_LINE_MAX_BYTES,
    PipelineOptions, ShownOrientation, SourceState,
};
use imulab_core::formats::baud::simulate_wrong_baud;
use imulab_core::formats::{FormatKind, OrientationSource};
use imulab_core::rotation::{angular_distance_rad, quat_from_ypr};
use nalgebra::{UnitQuaternion, Vector3};

const DEG: f64 = std::f64::consts::PI / 180.0;

/// NED orientation of an NWU one (half turn about north).
fn ned(nwu: UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI) * nwu
}

fn feed_chunked(p: &mut LivePipeline, bytes: &[u8], chunk: usize, t0: f64) -> f64 {
    let mut now = t0;
    for c in bytes.chunks(chunk.max(1)) {
        now += 0.001;
        p.feed(c, now);
    }
    now
}

/// An x-IMU3 stream: 400 Hz inertial, 20 Hz magnetometer, 100 Hz quaternion (a slow turn about
/// up, NWU), 1 Hz temperature, a notification and a command response in between.
fn ximu3_stream(secs: f64) -> (String, usize, usize, UnitQuaternion<f64>) {
    let mut s =
        String::from("{\"ping\":{\"interface\":\"USB\",\"name\":\"x-IMU3\",\"sn\":\"0123\"}}\n");
    let n = (secs * 400.0) as usize;
    let mut quats = 0;
    let mut last = UnitQuaternion::identity();
    for i in 0..n {
        let ts = 1_000_000 + i as u64 * 2500;
        if i % 20 == 0 {
            let _ = writeln!(s, "M,{ts},0.4000,0.0000,-0.9000");
        }
        let _ = writeln!(s, "I,{ts},0.0000,0.0000,10.0000,0.0000,0.0000,1.0000");
        if i % 4 == 0 {
            let yaw = 10.0 * DEG * (i as f64 / 400.0);
            let q = quat_from_ypr(yaw, 0.0, 0.0);
            let _ = writeln!(s, "Q,{ts},{:.4},{:.4},{:.4},{:.4}", q.w, q.i, q.j, q.k);
            quats += 1;
            last = q;
        }
        if i % 400 == 0 {
            let _ = writeln!(s, "T,{ts},25.0000");
        }
        if i == n / 2 {
            let _ = writeln!(s, "N,{ts},Button pressed.");
        }
    }
    (s, n, quats, last)
}

#[test]
fn ximu3_stream_in_any_chunking_device_orientation_wins() {
    let (text, inertial, quats, last) = ximu3_stream(2.0);
    for chunk in [1, 3, 17, 4096, 1 << 20] {
        let mut p = LivePipeline::new(PipelineOptions::default());
        feed_chunked(&mut p, text.as_bytes(), chunk, 0.0);
        assert_eq!(p.format(), Some(FormatKind::XImu3Ascii), "chunk {chunk}");
        assert_eq!(p.samples_total(), inertial as u64, "chunk {chunk}");
        assert_eq!(p.device_orientations_total(), quats as u64, "chunk {chunk}");
        // The console has exactly the command response and the notification.
        let texts: Vec<&str> = p.console().iter().map(|l| l.text.as_str()).collect();
        assert_eq!(p.unknown_lines(), 2, "chunk {chunk}: {texts:?}");
        assert!(texts[0].starts_with("{\"ping\""), "{texts:?}");
        assert!(texts[1].starts_with("N,"), "{texts:?}");
        // Magnetometer readings joined the inertial samples: 20 Hz of them, each once.
        let mags = p
            .history()
            .iter()
            .filter(|s| s.sample.mag_ut.is_some())
            .count();
        assert_eq!(mags, inertial / 20, "chunk {chunk}");
        // The device's orientation is shown, in NED, and each sample carries it.
        assert_eq!(
            p.shown_orientation(),
            ShownOrientation::Device(OrientationSource::XImu3Quaternion)
        );
        let err = angular_distance_rad(&p.earth_from_body(), &ned(last)) / DEG;
        assert!(err < 0.02, "chunk {chunk}: {err}°");
        let latest = p.latest().expect("samples");
        assert!(angular_distance_rad(&latest.earth_from_body, &ned(last)) / DEG < 0.02);
    }
}

#[test]
fn orientation_only_device_is_shown_not_fused() {
    // Adafruit ahrs_fusion_usb: Orientation: and Quaternion: lines of one Mahony state, 20 Hz.
    let mut p = LivePipeline::new(PipelineOptions::default());
    let mut now = 0.0;
    let mut expected = UnitQuaternion::identity();
    for i in 0..100 {
        let q = quat_from_ypr((f64::from(i) * 2.0) * DEG, 15.0 * DEG, -30.0 * DEG);
        let line = format!(
            "Orientation: {:.2}, {:.2}, {:.2}\r\nQuaternion: {:.4}, {:.4}, {:.4}, {:.4}\r\n",
            f64::from(i) * 2.0 + 180.0,
            15.0,
            -30.0,
            q.w,
            q.i,
            q.j,
            q.k
        );
        now += 0.05;
        p.feed(line.as_bytes(), now);
        expected = ned(q);
    }
    assert_eq!(p.format(), Some(FormatKind::AdafruitAhrs));
    assert_eq!(p.samples_total(), 0);
    assert!(p.history().is_empty());
    assert_eq!(p.unknown_lines(), 0);
    // The first Orientation: line (before any Quaternion: line), then the 100 Quaternion: lines
    // (the same state with more digits; the later Orientation: lines are read, not used).
    assert_eq!(p.device_orientations_total(), 101);
    let err = angular_distance_rad(&p.earth_from_body(), &expected) / DEG;
    assert!(err < 0.02, "{err}°");
    assert_eq!(
        p.shown_orientation(),
        ShownOrientation::Device(OrientationSource::AdafruitQuaternion)
    );
    let rate = p.device_orientation_rate_hz().unwrap_or(0.0);
    assert!((rate - 20.0).abs() < 1.0, "{rate} Hz");
    // Long after the device stopped, its last orientation is still what is shown (nothing
    // else to show).
    p.feed(b"", now + 100.0);
    assert!(angular_distance_rad(&p.earth_from_body(), &expected) / DEG < 0.02);
}

#[test]
fn mixed_sensor_and_orientation_lines_device_wins_then_fusion_takes_over() {
    let mut p = LivePipeline::new(PipelineOptions::default());
    let device = quat_from_ypr(0.0, 0.0, 0.0);
    let mut now = 0.0;
    // A board flat (accelerometer +1 g on z), sending Raw: and Quaternion: lines.
    for _ in 0..100 {
        now += 0.01;
        p.feed(
            b"Raw:0,0,8192,0,0,0,200,0,-450\r\nQuaternion: 1.0000, 0.0000, 0.0000, 0.0000\r\n",
            now,
        );
    }
    assert_eq!(p.format(), Some(FormatKind::MotionCal));
    assert_eq!(p.samples_total(), 99);
    assert!(matches!(p.shown_orientation(), ShownOrientation::Device(_)));
    assert!(angular_distance_rad(&p.earth_from_body(), &ned(device)) < 1e-9);
    assert!(
        angular_distance_rad(&p.latest().expect("samples").earth_from_body, &ned(device)) < 1e-9
    );
    // The Quaternion: lines stop; after the hold time the fused orientation is shown.
    let t_stop = now;
    while now < t_stop + DEVICE_ORIENTATION_HOLD_SECS + 0.5 {
        now += 0.01;
        p.feed(b"Raw:0,0,8192,0,0,0,200,0,-450\r\n", now);
    }
    assert_eq!(p.shown_orientation(), ShownOrientation::Fused);
    // Flat board, fused: the accelerometer reads +1 g on z, so body z points up (−D), as the
    // device's own quaternion (identity in NWU) said.
    let z = p.earth_from_body() * Vector3::z();
    assert!(z.z < -0.99, "{z}");
}

/// `Raw:` lines as an Adafruit calibration sketch prints them.
fn raw_lines(n: usize) -> Vec<u8> {
    let mut out = Vec::new();
    for i in 0..n {
        let a = i as f64 * 0.05;
        out.extend_from_slice(
            format!(
                "Raw:{},{},{},{},{},{},{},{},{}\r\n",
                (2400.0 * a.sin()) as i32,
                (1600.0 * a.cos()) as i32,
                7600 + (i % 7) as i32,
                (i % 13) as i32 - 6,
                (i % 5) as i32 - 2,
                (i % 9) as i32 - 4,
                (250.0 * a.cos()) as i32 + 120,
                (250.0 * a.sin()) as i32 - 80,
                -430 + (i % 11) as i32
            )
            .as_bytes(),
        );
    }
    out
}

/// A serial device whose bytes the test sets (a port at the wrong rate, then the right one).
struct Scripted {
    queue: Vec<Vec<u8>>,
}

impl LiveSource for Scripted {
    fn name(&self) -> String {
        "scripted serial".to_owned()
    }
    fn poll(&mut self, _now_secs: f64) -> Vec<u8> {
        if self.queue.is_empty() {
            Vec::new()
        } else {
            self.queue.remove(0)
        }
    }
    fn state(&self) -> SourceState {
        SourceState::Streaming
    }
    fn disconnect(&mut self, _reason: &str) {}
}

#[test]
fn wrong_baud_rate_is_diagnosed_and_the_stream_recovers_when_fixed() {
    // A 9600-baud sketch read at 115200: what the port really receives.
    let text = raw_lines(400);
    let wrong = simulate_wrong_baud(&text, 9_600, 115_200, 500, true);
    let mut p = LivePipeline::new(PipelineOptions::default());
    let now = feed_chunked(&mut p, &wrong, 61, 0.0);
    assert_eq!(p.samples_total(), 0);
    let d = p.baud_diagnosis(Some(115_200)).expect("a baud diagnosis");
    assert_eq!(d.suggestions.first(), Some(&9_600), "{d:?}");
    let msg = d.message().unwrap_or_default();
    assert!(
        msg.contains("wrong baud rate") && msg.contains("9600"),
        "{msg}"
    );
    // A 57600 device on the same port.
    let wrong = simulate_wrong_baud(&text, 57_600, 115_200, 2_000, true);
    let mut q = LivePipeline::new(PipelineOptions::default());
    feed_chunked(&mut q, &wrong, 61, 0.0);
    let d = q.baud_diagnosis(Some(115_200)).expect("a baud diagnosis");
    assert_eq!(d.suggestions.first(), Some(&57_600), "{d:?}");
    // A 115200 device read at 9600: faster rates suggested, 115200 first.
    let wrong = simulate_wrong_baud(&text, 115_200, 9_600, 7_000, true);
    let mut r = LivePipeline::new(PipelineOptions::default());
    feed_chunked(&mut r, &wrong, 61, 0.0);
    let d = r.baud_diagnosis(Some(9_600)).expect("a baud diagnosis");
    assert_eq!(d.suggestions.first(), Some(&115_200), "{d:?}");

    // The rate is fixed (same pipeline, as after Reconnect): samples flow, the hint goes away.
    let good = raw_lines(300);
    feed_chunked(&mut p, &good, 61, now);
    assert_eq!(p.format(), Some(FormatKind::MotionCal));
    // At most the first line (glued to the garbage before it) and the held-back last are lost.
    assert!(p.samples_total() >= 298, "{}", p.samples_total());
    assert!(p.baud_diagnosis(Some(115_200)).is_none());
    // A readable stream never gets a hint.
    assert!(r.baud_diagnosis(Some(115_200)).is_some());
    let mut fine = LivePipeline::new(PipelineOptions::default());
    feed_chunked(&mut fine, &good, 61, 0.0);
    assert!(fine.baud_diagnosis(Some(115_200)).is_none());

    // Through a session (a source handed in directly: its rate is unknown) into the status.
    let wrong = simulate_wrong_baud(&text, 9_600, 115_200, 500, true);
    let mut session = LiveSession::new(Box::new(Scripted {
        queue: wrong.chunks(512).map(<[u8]>::to_vec).collect(),
    }));
    for k in 1..=40 {
        session.step(f64::from(k) / 60.0);
    }
    let hint = session.status().baud_hint.expect("a hint in the status");
    assert!(hint.contains("slower than the port's rate"), "{hint}");
    assert!(session.baud_hint().is_some());
}

#[test]
fn partial_garbage_and_very_long_lines_stay_bounded() {
    let mut p = LivePipeline::new(PipelineOptions {
        console_lines: 50,
        ..PipelineOptions::default()
    });
    // 1 MB without a newline, in pieces, then its end and good lines.
    let long = vec![b'7'; 1 << 20];
    feed_chunked(&mut p, &long, 65_536, 0.0);
    p.feed(b"\nQ,1,1.0000,0.0000,0.0000,0.0000\n", 1.0);
    let first = p.console().front().expect("the long line in the console");
    assert!(first.text.chars().count() <= imulab_app::live::CONSOLE_LINE_MAX_CHARS + 1);
    assert!(first.text.ends_with('…'));
    let _ = PARTIAL_LINE_MAX_BYTES;
    // Garbage with and without newlines between x-IMU3 messages, split at every byte.
    let mut bytes = Vec::new();
    for i in 0..200u32 {
        bytes.extend_from_slice(format!("I,{},0,0,0,0,0,1\n", 2 + i).as_bytes());
        if i % 10 == 0 {
            bytes.extend_from_slice(b"\xff\x00\xfe\x80garbage");
            bytes.push(b'\n');
        }
    }
    let samples_before = p.samples_total();
    feed_chunked(&mut p, &bytes, 1, 2.0);
    assert_eq!(p.samples_total() - samples_before, 200);
    assert!(p.console().len() <= 50);
    assert_eq!(p.unknown_lines(), 1 + 20);
}

/// `Raw:` lines carry no time: the pipeline times them at the rate they arrive at, measured
/// over seconds, so a board printing at 50 or 200 Hz (delivered in USB-sized bursts, read once
/// a frame) is integrated over its real sample period, not the 100 Hz `MotionCal` assumes.
#[test]
fn raw_lines_are_timed_at_the_rate_they_arrive_at() {
    for (rate_hz, burst) in [(50.0, 4_u64), (200.0, 16)] {
        let mut p = LivePipeline::new(PipelineOptions::default());
        // Turning at 90 °/s about z: 1440 counts of 1/16 °/s.
        let line = "Raw:0,0,8192,0,0,1440,200,0,-450\n";
        let mut printed = 0_u64;
        let mut sent = 0_u64;
        for frame in 0..(8 * 60) {
            let now = f64::from(frame) / 60.0;
            printed = printed.max((now * rate_hz) as u64);
            // The port hands over whole bursts.
            let upto = printed / burst * burst;
            let chunk = line.repeat(usize::try_from(upto - sent).expect("small"));
            sent = upto;
            p.feed(chunk.as_bytes(), now);
        }
        let timing = p.timing_rate_hz().expect("untimed lines");
        assert!(
            (timing / rate_hz - 1.0).abs() < 0.03,
            "{rate_hz} Hz: timed at {timing}"
        );
        // The last second of samples is spaced at the board's period.
        let last: Vec<f64> = p
            .history()
            .iter()
            .rev()
            .take(rate_hz as usize)
            .map(|s| s.sample.time_secs)
            .collect();
        let dt = (last[0] - last[last.len() - 1]) / (last.len() - 1) as f64;
        assert!((dt * rate_hz - 1.0).abs() < 0.03, "{rate_hz} Hz: dt {dt}");
    }
    // A rate fixed by the caller (the simulator's, `record --rate-hz`) is kept.
    let mut p = LivePipeline::new(PipelineOptions {
        assumed_rate_hz: Some(100.0),
        ..PipelineOptions::default()
    });
    for frame in 0..120 {
        p.feed(b"Raw:0,0,8192,0,0,0,200,0,-450\n", f64::from(frame) / 60.0);
    }
    assert_eq!(p.timing_rate_hz(), Some(100.0));
    let h = p.history();
    assert!((h[1].sample.time_secs - h[0].sample.time_secs - 0.01).abs() < 1e-12);
}

/// The board's `Cal1:`/`Cal2:` echo is what confirms Send Cal: the console shows it as used,
/// and it is not counted among the lines not understood; `Adafruit_AHRS`'s
/// `calibrated_orientation` `Raw:` lines (decimals, SI) are read as SI and the console says so.
#[test]
fn the_console_marks_the_echo_used_and_notes_si_raw_lines() {
    use imulab_app::live::{RAW_SI_NOTE, USED_SEND_CAL_ECHO};
    let mut p = LivePipeline::new(PipelineOptions::default());
    p.feed(
        b"Raw:8192,0,-8192,16,-32,160,100,-250,400\n\
          Cal1:0.000,0.000,0.000,0.000,0.000,0.000,12.500,-8.250,25.000,49.000\n\
          Cal2:1.0625,0.0313,-0.0313,0.0313,0.9375,0.0469,-0.0313,0.0469,1.0156\n\
          hello\n",
        0.0,
    );
    let used: Vec<Option<&str>> = p.console().iter().map(|l| l.used).collect();
    assert_eq!(
        used,
        [Some(USED_SEND_CAL_ECHO), Some(USED_SEND_CAL_ECHO), None]
    );
    assert_eq!(p.unknown_lines(), 1);

    let mut p = LivePipeline::new(PipelineOptions::default());
    p.feed(
        b"Raw: 0.1234, -0.2500, 9.7801, 1.5000, -2.0000, 10.0000, 21.3000, -4.7000, -38.2500\r\n\
          Orientation: 181.25 -0.50 1.75\r\n\
          Raw: 0.1234, -0.2500, 9.7801, 1.5000, -2.0000, 10.0000, 21.3000, -4.7000, -38.2500\r\n",
        0.0,
    );
    assert!(p.raw_lines_are_si());
    assert!(p.console().iter().any(|l| l.text == RAW_SI_NOTE));
    let a = p
        .latest()
        .expect("a sample")
        .sample
        .accel_m_per_s2
        .expect("accel");
    assert!((a.z - 9.7801).abs() < 1e-12, "{a}");
}
