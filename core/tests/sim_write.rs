//! The x-io CSV writer: exact header, unit conversion, round trip through a minimal parser,
//! gzip. (The project's real parser is tested separately in `formats_*.rs`.)

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, gzip, write_xio_csv, xio_csv_string};
use imulab_core::sim::{SimConfig, demo_config, simulate};
use nalgebra::Vector3;
use std::io::Read;

const FULL_HEADER: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),\
Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),\
Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)";

/// Minimal reader of what the writer writes: full 10-column layout, back to SI.
fn read_back(text: &str) -> Vec<ImuSample> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(FULL_HEADER));
    lines
        .map(|line| {
            let v: Vec<f64> = line
                .split(',')
                .map(|f| f.parse().expect("number"))
                .collect();
            assert_eq!(v.len(), 10, "line {line}");
            ImuSample {
                time_secs: v[0],
                gyro_rad_per_s: Some(Vector3::new(v[1], v[2], v[3]).map(f64::to_radians)),
                accel_m_per_s2: Some(Vector3::new(v[4], v[5], v[6]) * STANDARD_GRAVITY_M_PER_S2),
                mag_ut: Some(Vector3::new(v[7], v[8], v[9])),
            }
        })
        .collect()
}

fn max_rel_error(a: &[ImuSample], b: &[ImuSample]) -> f64 {
    assert_eq!(a.len(), b.len());
    let rel = |x: Option<Vector3<f64>>, y: Option<Vector3<f64>>| {
        let (x, y) = (x.expect("x"), y.expect("y"));
        x.iter()
            .zip(y.iter())
            .map(|(p, q)| {
                if *p == 0.0 {
                    q.abs()
                } else {
                    ((p - q) / p).abs()
                }
            })
            .fold(0.0, f64::max)
    };
    a.iter()
        .zip(b)
        .map(|(s, t)| {
            assert_eq!(
                s.time_secs.to_bits(),
                t.time_secs.to_bits(),
                "time round-trips exactly"
            );
            rel(s.gyro_rad_per_s, t.gyro_rad_per_s)
                .max(rel(s.accel_m_per_s2, t.accel_m_per_s2))
                .max(rel(s.mag_ut, t.mag_ut))
        })
        .fold(0.0, f64::max)
}

#[test]
fn header_and_units_are_x_io() {
    let s = ImuSample {
        time_secs: 0.5,
        gyro_rad_per_s: Some(Vector3::new(
            std::f64::consts::PI,
            0.0,
            -std::f64::consts::FRAC_PI_2,
        )),
        accel_m_per_s2: Some(Vector3::new(0.0, 0.0, STANDARD_GRAVITY_M_PER_S2)),
        mag_ut: Some(Vector3::new(20.0, -3.5, 44.0)),
    };
    let text = xio_csv_string(&[s], &CsvWriteOptions::default());
    assert_eq!(
        text,
        format!("{FULL_HEADER}\n0.5,180,0,-90,0,0,1,20,-3.5,44\n")
    );
}

#[test]
fn only_present_sensors_are_written() {
    let mag_only = ImuSample {
        time_secs: 1.0,
        gyro_rad_per_s: None,
        accel_m_per_s2: None,
        mag_ut: Some(Vector3::new(1.0, 2.0, 3.0)),
    };
    let text = xio_csv_string(&[mag_only], &CsvWriteOptions::default());
    assert_eq!(
        text,
        "Time (s),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n1,1,2,3\n"
    );
    // A sample lacking a written sensor leaves its fields empty.
    let gyro_only = ImuSample {
        time_secs: 2.0,
        gyro_rad_per_s: Some(Vector3::zeros()),
        accel_m_per_s2: None,
        mag_ut: None,
    };
    let text = xio_csv_string(&[mag_only, gyro_only], &CsvWriteOptions::default());
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[1], "1,,,,1,2,3");
    assert_eq!(lines[2], "2,0,0,0,,,");
}

#[test]
fn shortest_round_trip_is_exact_to_two_roundings() {
    let out = simulate(&SimConfig {
        timestamp_jitter_secs: 0.002,
        ..demo_config()
    })
    .expect("valid");
    let text = xio_csv_string(&out.samples, &CsvWriteOptions::default());
    let back = read_back(&text);
    let err = max_rel_error(&out.samples, &back);
    println!("shortest round trip: max relative error {err:e}");
    assert!(err <= 4.5e-16, "relative error {err}");
}

#[test]
fn significant_digits_bound_the_error() {
    let out = simulate(&demo_config()).expect("valid");
    for digits in [4usize, 7, 10] {
        let options = CsvWriteOptions {
            significant_digits: Some(digits),
        };
        let text = xio_csv_string(&out.samples, &options);
        let err = max_rel_error(&out.samples, &read_back(&text));
        let bound = 0.5 * 10f64.powi(1 - digits as i32) * (1.0 + 1e-9);
        println!(
            "{digits} digits: max relative error {err:e} (bound {bound:e}), {} bytes",
            text.len()
        );
        assert!(err <= bound, "{digits} digits: {err} > {bound}");
    }
}

#[test]
fn streamed_equals_string_and_gzip_round_trips() {
    let out = simulate(&demo_config()).expect("valid");
    let options = CsvWriteOptions {
        significant_digits: Some(7),
    };
    let text = xio_csv_string(&out.samples, &options);
    let mut streamed = Vec::new();
    write_xio_csv(&mut streamed, &out.samples, &options).expect("write to Vec");
    assert_eq!(streamed, text.as_bytes());

    let gz = gzip(text.as_bytes());
    assert_eq!(&gz[..2], &[0x1f, 0x8b], "gzip magic");
    let mut unzipped = String::new();
    flate2::read::GzDecoder::new(&gz[..])
        .read_to_string(&mut unzipped)
        .expect("valid gzip");
    assert_eq!(unzipped, text);
    println!(
        "demo at 7 digits: {} bytes CSV, {} bytes gzip",
        text.len(),
        gz.len()
    );
    assert!(gz.len() < text.len() / 2);
}

#[test]
fn non_finite_values_are_written_not_panicked() {
    let s = ImuSample {
        time_secs: f64::NAN,
        gyro_rad_per_s: Some(Vector3::new(f64::NAN, f64::INFINITY, f64::NEG_INFINITY)),
        accel_m_per_s2: Some(Vector3::zeros()),
        mag_ut: Some(Vector3::new(0.0, -0.0, 1e-300)),
    };
    for digits in [None, Some(1), Some(17), Some(0), Some(100)] {
        let text = xio_csv_string(
            &[s],
            &CsvWriteOptions {
                significant_digits: digits,
            },
        );
        assert!(
            text.lines()
                .nth(1)
                .expect("row")
                .starts_with("NaN,NaN,inf,-inf,")
        );
    }
    assert_eq!(
        xio_csv_string(&[], &CsvWriteOptions::default()),
        "Time (s)\n"
    );
}
