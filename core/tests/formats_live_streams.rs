//! What a live reader joining a stream at any line needs from the parser: `Adafruit_AHRS`'s
//! `calibrated_orientation` lines (labelled `Raw:` but calibrated m/s², °/s, µT with 4
//! decimals, in that sketch's exact print format) read as SI; a CSV header without units that
//! shows samples within seconds; headerless rows (the header printed before the reader joined);
//! a stray line of three numbers that does not lock the stream as an `x,y,z` dump; and which
//! formats carry their own timestamps.

use std::fmt::Write as _;

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::formats::{
    FormatKind, ImuSample, LIVE_INFER_ROWS, LIVE_XYZ_ROWS, ParseOptions, StreamParser,
};
use nalgebra::Vector3;

const DEG: f64 = std::f64::consts::PI / 180.0;

fn live() -> StreamParser {
    StreamParser::new(ParseOptions {
        live: true,
        ..ParseOptions::default()
    })
}

fn feed_lines(p: &mut StreamParser, text: &str) -> Vec<ImuSample> {
    let mut out = Vec::new();
    for line in text.split_inclusive('\n') {
        p.feed(line.as_bytes());
        out.extend(p.take_samples());
    }
    out
}

/// One loop of `calibrated_orientation.ino` as it prints it: `Serial.print("Raw: ")`, nine
/// values with `Serial.print(x, 4)` joined by `", "`, then `Orientation: heading pitch roll`
/// (2 decimals, spaces) and `Took N ms`.
fn calibrated_orientation_loop(a: [f64; 3], g_dps: [f64; 3], m_ut: [f64; 3]) -> String {
    let v: Vec<String> = a
        .iter()
        .chain(&g_dps)
        .chain(&m_ut)
        .map(|x| format!("{x:.4}"))
        .collect();
    format!(
        "Raw: {}\r\nOrientation: 181.25 -0.50 1.75\r\nTook 3 ms\r\n",
        v.join(", ")
    )
}

#[test]
fn calibrated_orientation_raw_lines_are_read_as_si() {
    let mut text = String::from("Failed to initialize calibration helper\r\n");
    for k in 0..20 {
        let k = f64::from(k);
        text.push_str(&calibrated_orientation_loop(
            [0.1234, -0.25 + 0.01 * k, 9.7801],
            [1.5, -2.0, 10.0 + k],
            [21.3, -4.7, -38.25],
        ));
    }
    for p in [live(), StreamParser::new(ParseOptions::default())] {
        let mut p = p;
        let samples = feed_lines(&mut p, &text);
        assert!(p.raw_lines_are_si());
        assert_eq!(p.format(), Some(FormatKind::MotionCal));
        // Each Raw: line is held until the next one (a Uni: twin may follow): 19 so far.
        assert_eq!(samples.len(), 19);
        let s = samples[3];
        let a = s.accel_m_per_s2.expect("accel");
        assert!(
            (a - Vector3::new(0.1234, -0.22, 9.7801)).norm() < 1e-12,
            "{a}"
        );
        assert!(
            (a.norm() - 9.78).abs() < 0.01,
            "the accelerometer is about 1 g"
        );
        let g = s.gyro_rad_per_s.expect("gyro");
        assert!(
            (g - Vector3::new(1.5, -2.0, 13.0) * DEG).norm() < 1e-12,
            "{g}"
        );
        let m = s.mag_ut.expect("mag");
        assert!((m - Vector3::new(21.3, -4.7, -38.25)).norm() < 1e-12, "{m}");
        let recording = p.into_recording().expect("recording");
        assert!(
            recording
                .warnings
                .iter()
                .any(|w| w.contains("calibrated_orientation")),
            "{:?}",
            recording.warnings
        );
        // Its Orientation: lines are still the device's orientations.
        assert_eq!(recording.orientations.len(), 20);
    }
    // MotionCal's integer counts are still counts.
    let mut p = live();
    let samples = feed_lines(
        &mut p,
        &"Raw:8192,0,-8192,16,-32,160,100,-250,400\n".repeat(3),
    );
    assert!(!p.raw_lines_are_si());
    let a = samples[0].accel_m_per_s2.expect("accel");
    assert!((a - Vector3::new(1.0, 0.0, -1.0) * STANDARD_GRAVITY_M_PER_S2).norm() < 1e-9);
}

fn rows(n: usize, fields: usize, rate_hz: f64) -> String {
    let mut s = String::new();
    for i in 0..n {
        let t = i as f64 / rate_hz;
        // deg/s, g, µT: magnitudes the inference tells apart.
        let row = [t, 0.5, -0.25, 12.0, 0.01, -0.02, 1.0, 21.3, -4.7, -38.2];
        let row = &row[row.len() - fields..];
        let text: Vec<String> = row.iter().map(ToString::to_string).collect();
        s.push_str(&text.join(","));
        s.push('\n');
    }
    s
}

#[test]
fn a_live_header_without_units_shows_samples_within_seconds() {
    let text = format!(
        "t,gx,gy,gz,ax,ay,az,mx,my,mz\n{}",
        rows(LIVE_INFER_ROWS, 10, 100.0)
    );
    let mut p = live();
    let samples = feed_lines(&mut p, &text);
    assert_eq!(
        samples.len(),
        LIVE_INFER_ROWS,
        "all rows out once their units are inferred"
    );
    let s = samples[10];
    assert!((s.time_secs - 0.1).abs() < 1e-12);
    assert!((s.gyro_rad_per_s.expect("gyro").z - 12.0 * DEG).abs() < 1e-12);
    assert!((s.accel_m_per_s2.expect("accel").z - STANDARD_GRAVITY_M_PER_S2).abs() < 1e-9);
    assert_eq!(p.has_timestamps(), Some(true));
    // A file still waits for 4096 rows before deciding.
    let mut file = StreamParser::new(ParseOptions::default());
    assert!(feed_lines(&mut file, &text).is_empty());
}

#[test]
fn live_rows_without_a_header_are_read_in_xio_column_order() {
    for (fields, timestamps) in [(10, true), (9, false)] {
        let mut p = live();
        let samples = feed_lines(&mut p, &rows(LIVE_INFER_ROWS + 5, fields, 50.0));
        assert_eq!(samples.len(), LIVE_INFER_ROWS + 5, "{fields} columns");
        assert_eq!(p.has_timestamps(), Some(timestamps));
        let s = samples[7];
        assert!((s.gyro_rad_per_s.expect("gyro").x - 0.5 * DEG).abs() < 1e-12);
        assert!((s.accel_m_per_s2.expect("accel").z - STANDARD_GRAVITY_M_PER_S2).abs() < 1e-9);
        assert!((s.mag_ut.expect("mag") - Vector3::new(21.3, -4.7, -38.2)).norm() < 1e-12);
        if timestamps {
            assert!((s.time_secs - 7.0 / 50.0).abs() < 1e-12);
        }
        let warnings = p.into_recording().expect("recording").warnings;
        assert!(
            warnings.iter().any(|w| w.contains("without a header")),
            "{warnings:?}"
        );
    }
    // A file keeps refusing them: a headerless row of ten numbers means nothing for sure.
    let mut file = StreamParser::new(ParseOptions::default());
    feed_lines(&mut file, &rows(10, 10, 50.0));
    assert!(file.detection_failed());
}

#[test]
fn one_line_of_three_numbers_does_not_lock_a_live_stream() {
    // Joined in the middle of a line: its tail is three numbers; then Raw: lines.
    let mut p = live();
    let text = format!(
        "0.25,-4.5,9.75\n{}",
        "Raw:8192,0,-8192,16,-32,160,100,-250,400\n".repeat(5)
    );
    let samples = feed_lines(&mut p, &text);
    assert_eq!(p.format(), Some(FormatKind::MotionCal));
    assert_eq!(samples.len(), 4);
    assert_eq!(p.has_timestamps(), Some(false));
    // A real x,y,z dump is still one, once LIVE_XYZ_ROWS rows of three numbers have come,
    // and none of them is lost.
    let mut p = live();
    let mut dump = String::new();
    for i in 0..LIVE_XYZ_ROWS + 3 {
        writeln!(dump, "{i}.5,-20,40").expect("write to a String");
    }
    let samples = feed_lines(&mut p, &dump);
    assert_eq!(p.format(), Some(FormatKind::MagXyz));
    assert_eq!(samples.len(), LIVE_XYZ_ROWS + 3);
    assert!((samples[0].mag_ut.expect("mag").x - 0.5).abs() < 1e-12);
}
