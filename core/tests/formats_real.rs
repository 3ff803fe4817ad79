//! Parsers against the real recordings in `../shared/data` (skipped with a notice when absent).

mod formats_support;

use formats_support::read;
use imulab_core::formats::{
    FormatKind, ParseOptions, StreamParser, TimeSource, UnitSource, parse_bytes,
};

const DEG: f64 = std::f64::consts::PI / 180.0;
const G0: f64 = 9.806_65;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

#[test]
fn xio_fusion_example() {
    let Some(bytes) = read("real/xio_fusion_sensor_data.csv") else {
        return;
    };
    let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert_eq!(rec.samples.len(), 13_514);
    assert!(rec.sensors.gyro && rec.sensors.accel && rec.sensors.mag);
    let first = rec.samples[0];
    assert_eq!(first.time_secs.to_bits(), 0.0f64.to_bits());
    let g = first.gyro_rad_per_s.expect("gyro");
    assert!(close(g.x, 0.016_446_19 * DEG, 1e-15));
    let a = first.accel_m_per_s2.expect("accel");
    assert!(close(a.z, 0.997_080_7 * G0, 1e-15));
    let m = first.mag_ut.expect("mag");
    assert!(close(m.x, 15.3017, 1e-15));
    let last = rec.samples[rec.samples.len() - 1];
    assert!(close(last.time_secs, 135.326_642, 1e-15));
    assert!(close(last.mag_ut.expect("mag").z, -40.62421, 1e-15));
    let rate = rec.rate_hz().expect("rate");
    assert!((99.0..101.0).contains(&rate), "rate {rate}");
    let hold = rec.sample_and_hold.mag.expect("mag hold");
    assert!(hold.sample_and_hold, "{hold:?}");
    let eff = hold.effective_rate_hz.expect("effective rate");
    assert!((15.0..25.0).contains(&eff), "mag effective rate {eff}");
    assert!(!rec.sample_and_hold.gyro.expect("gyro").sample_and_hold);
    let units = &rec.units;
    assert_eq!(
        units.gyro.as_ref().expect("gyro").determined_by,
        UnitSource::Header
    );
    assert_eq!(units.gyro.as_ref().expect("gyro").source_unit, "deg/s");
    assert_eq!(rec.timing.source, TimeSource::Timestamps);
    let json = serde_json::to_string_pretty(&rec.summary()).expect("json");
    println!("{json}");
    assert!(json.contains("\"gyro_rad_per_s\""));
}

#[test]
fn vqf_test_recording() {
    let Some(bytes) = read("real/vqf_tests_imu_data.csv") else {
        return;
    };
    let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert_eq!(rec.samples.len(), 13_500);
    let rate = rec.rate_hz().expect("rate");
    assert!((rate - 285.714).abs() < 0.01, "rate {rate}");
    let last = rec.samples[13_499];
    assert!(close(last.time_secs, 47.2465, 1e-15));
    assert!(close(last.mag_ut.expect("mag").x, -1.225_674, 1e-15));
    assert_eq!(rec.timing.gaps, 0, "{:?}", rec.timing);
    println!(
        "{}",
        serde_json::to_string_pretty(&rec.summary()).expect("json")
    );
}

#[test]
fn broad_gzip_trial() {
    let Some(bytes) = read("broad/01_undisturbed_slow_rotation_A.csv.gz") else {
        return;
    };
    let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
    assert!(rec.compressed);
    assert_eq!(rec.format, FormatKind::XioCsv);
    assert_eq!(rec.samples.len(), 56_940);
    let rate = rec.rate_hz().expect("rate");
    assert!((rate - 285.714).abs() < 0.05, "rate {rate}");
    let first = rec.samples[0];
    assert!(close(
        first.gyro_rad_per_s.expect("g").x,
        -0.061 * DEG,
        1e-15
    ));
    let last = rec.samples[56_939];
    assert!(close(last.time_secs, 199.2865, 1e-15));
    assert!(close(last.mag_ut.expect("m").z, -39.45508, 1e-15));
    // Streamed in odd chunks, the same samples.
    let mut p = StreamParser::new(ParseOptions::default());
    for c in bytes.chunks(777) {
        p.feed(c);
    }
    let rec2 = p.into_recording().expect("parses");
    assert_eq!(rec.samples, rec2.samples);
}

#[test]
fn magcal_xyz_dumps() {
    let Some(bytes) = read("magcal/jremington_icm_20948_cal_mag.csv") else {
        return;
    };
    let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
    assert_eq!(rec.format, FormatKind::MagXyz);
    assert_eq!(rec.samples.len(), 300);
    assert!(!rec.mag_is_scaled());
    let m = rec.samples[0].mag_ut.expect("mag");
    assert_eq!((m.x, m.y, m.z), (-231.0, 29.0, 161.0));
    let m = rec.samples[299].mag_ut.expect("mag");
    assert_eq!((m.x, m.y, m.z), (155.0, -88.0, -142.0));
    assert!(rec.warnings.iter().any(|w| w.contains("unscaled")));
    assert_eq!(
        rec.units.mag.as_ref().expect("mag").determined_by,
        UnitSource::Unknown
    );

    let Some(bytes) = read("magcal/jremington_mag3_raw.csv") else {
        return;
    };
    let rec = parse_bytes(&bytes, &ParseOptions::default()).expect("parses");
    assert_eq!(rec.samples.len(), 541);
    let m = rec.samples[0].mag_ut.expect("mag");
    assert_eq!((m.x, m.y, m.z), (9996.0, -9059.0, 5700.0));
    let m = rec.samples[540].mag_ut.expect("mag");
    assert_eq!((m.x, m.y, m.z), (7637.0, -4965.0, 7620.0));
}

#[test]
fn every_broad_trial_parses_cleanly() {
    let Some(dir) = formats_support::data_dir() else {
        return;
    };
    let Ok(entries) = std::fs::read_dir(dir.join("broad")) else {
        eprintln!("NOTICE: no broad/ directory; skipping");
        return;
    };
    let mut names: Vec<_> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".csv.gz"))
        .collect();
    names.sort();
    let mut imu_files = 0;
    for path in names {
        let bytes = std::fs::read(&path).expect("readable");
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let result = parse_bytes(&bytes, &ParseOptions::default());
        if name.ends_with(".truth.csv.gz") {
            // Orientation references are recognised and refused, not misread as sensors.
            assert!(
                matches!(
                    result,
                    Err(imulab_core::formats::ParseError::UnknownFormat { .. })
                ),
                "{name}: {result:?}"
            );
            continue;
        }
        let rec = result.expect("parses");
        imu_files += 1;
        assert_eq!(rec.format, FormatKind::XioCsv, "{name}");
        assert!(
            rec.sensors.gyro && rec.sensors.accel && rec.sensors.mag,
            "{name}"
        );
        let rate = rec.rate_hz().expect("rate");
        assert!((rate - 285.714).abs() < 0.05, "{name}: rate {rate}");
        let d = rec.duration_secs().expect("duration");
        assert!((150.0..230.0).contains(&d), "{name}: duration {d}");
        assert_eq!(rec.timing.backwards_steps, 0, "{name}");
    }
    assert_eq!(imu_files, 18);
}
