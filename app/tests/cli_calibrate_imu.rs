//! `imulab calibrate-imu` end to end: guided sessions written by `imulab simulate
//! --guided-imu` (an MPU-6050's errors), the calibration against the simulator's truth, the
//! JSON's keys, the exports, several recordings in one fit, and the refusals; and `imulab fuse
//! --imu-cal`, the calibration applied before fusion.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use imulab_app::cli::simulate::{SimulateArgs, config};
use imulab_core::calibration::imu::export::parse_json;
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use imulab_core::sim::SimConfig;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

#[path = "../../core/tests/imu_cal_truth/mod.rs"]
mod truth;

fn imulab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-calimu-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).expect("UTF-8")
}

/// An MPU-6050 simulated with `seed` into `name`: a guided session of `poses` attitudes, or
/// `seconds` of the demo's motion.
fn mpu6050(name: &str, seed: u64, poses: Option<usize>, seconds: Option<f64>) -> SimulateArgs {
    SimulateArgs {
        seconds,
        seed: Some(seed),
        rate_hz: None,
        digits: None,
        guided_imu: poses,
        grade: Some("mpu6050".to_owned()),
        out: temp_path(name),
    }
}

/// `imulab simulate` with `args`, and the configuration it simulated.
fn simulated(args: &SimulateArgs) -> SimConfig {
    let mut command = imulab();
    command.args(["simulate", "--seed", &args.seed.expect("seed").to_string()]);
    if let Some(grade) = &args.grade {
        command.args(["--grade", grade]);
    }
    if let Some(poses) = args.guided_imu {
        command.args(["--guided-imu", &poses.to_string()]);
    }
    if let Some(seconds) = args.seconds {
        command.args(["--seconds", &seconds.to_string()]);
    }
    ok(&command.arg("--out").arg(&args.out).output().expect("runs"));
    config(args).expect("valid")
}

/// A guided session of `poses` attitudes of the MPU-6050 drawn with `seed`.
fn guided(name: &str, poses: usize, seed: u64) -> (PathBuf, SimConfig) {
    let args = mpu6050(name, seed, Some(poses), None);
    (args.out.clone(), simulated(&args))
}

fn calibrate(files: &[&Path], extra: &[&str]) -> Output {
    imulab()
        .arg("calibrate-imu")
        .args(files)
        .args(extra)
        .output()
        .expect("runs")
}

/// The gyro bias the recording's samples carry on average (it walks a little).
fn mean_true_bias(config: &SimConfig) -> Vector3<f64> {
    let out = imulab_core::sim::simulate(config).expect("simulates");
    let series = &out.truth.gyro_bias_series_rad_per_s;
    series.iter().sum::<Vector3<f64>>() / series.len() as f64
}

fn check_truth(json: &str, config: &SimConfig, label: &str) {
    let cal = parse_json(json).expect("reads back");
    let e = truth::errors(&cal, config, &mean_true_bias(config));
    println!("{label}: {e:?}");
    // The core test's bounds (core/tests/calibration_imu.rs).
    assert!(e.accel_bias_mg < 1.0, "{label}: {e:?}");
    assert!(e.accel_scale < 5e-4, "{label}: {e:?}");
    assert!(e.gyro_bias_deg_per_s < 0.01, "{label}: {e:?}");
    assert!(e.gyro_scale < 2e-3, "{label}: {e:?}");
    assert!(e.misalignment_deg < 0.12, "{label}: {e:?}");
}

#[test]
fn a_simulated_guided_session_is_calibrated_to_its_truth_with_every_key() {
    let (file, config) = guided("session.csv", 16, 1);
    let json = ok(&calibrate(&[&file], &["--json"]));
    check_truth(&json, &config, "seed 1");
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    for key in [
        "gyro_bias_rad_per_s",
        "gyro_bias_sigma_rad_per_s",
        "accel_bias_g",
        "accel_bias_sigma_g",
        "gyro_scale_sigma",
        "accel_scale_sigma",
        "gyro_misalignment_sigma_rad",
        "accel_misalignment_sigma_rad",
        "turned_deg",
    ] {
        assert!(v[key].as_array().is_some(), "{key}: {v}");
    }
    for key in ["gyro_matrix", "accel_matrix"] {
        let rows = v[key].as_array().expect("rows");
        assert_eq!(rows.len(), 3);
        assert!(
            rows.iter()
                .all(|r| r.as_array().is_some_and(|r| r.len() == 3))
        );
    }
    assert!(
        v["gyro_model"]
            .as_str()
            .is_some_and(|m| m.contains("T_g * K_g"))
    );
    assert!(
        v["accel_model"]
            .as_str()
            .is_some_and(|m| m.contains("T_a * K_a"))
    );
    assert_eq!(v["still_poses"], 17);
    assert_eq!(v["recordings"], 1);
    // The noise the grade has: 0.005 °/s/√Hz and 400 µg/√Hz, to a tenth.
    let gyro_density = v["gyro_noise_density_rad_per_s_sqrt_hz"]
        .as_f64()
        .expect("f64");
    assert!(
        (gyro_density.to_degrees() / 0.005 - 1.0).abs() < 0.1,
        "{gyro_density}"
    );
    let accel_density = v["accel_noise_density_g_sqrt_hz"].as_f64().expect("f64");
    assert!(
        (accel_density / 400e-6 - 1.0).abs() < 0.1,
        "{accel_density}"
    );

    // The summary names what it found and the least turned axis.
    let text = ok(&calibrate(&[&file], &[]));
    for part in [
        "17 still poses",
        "gyroscope",
        "accelerometer",
        "misalignment",
        "least turned:",
    ] {
        assert!(text.contains(part), "{part}: {text}");
    }

    // The exports: the JSON export is the --json object; the same bytes twice.
    let export = |format: &str, name: &str| {
        let out = temp_path(name);
        ok(&calibrate(
            &[&file],
            &["--export", format, "--out", out.to_str().expect("path")],
        ));
        std::fs::read_to_string(out).expect("written")
    };
    assert_eq!(export("json", "cal.json"), json);
    let header = export("c-header", "cal.h");
    assert_eq!(header, export("c-header", "cal2.h"));
    let cal = parse_json(&json).expect("reads");
    for (name, first) in [
        ("imulab_gyro_bias_rad_per_s[3]", cal.gyro_bias_rad_per_s.x),
        (
            "imulab_accel_bias_g[3]",
            cal.accel_bias_m_per_s2.x / 9.806_65,
        ),
        ("imulab_gyro_matrix[3][3]", cal.gyro_matrix[(0, 0)]),
        ("imulab_accel_matrix[3][3]", cal.accel_matrix[(0, 0)]),
    ] {
        let at = header
            .find(name)
            .unwrap_or_else(|| panic!("{name}: {header}"));
        let rest = &header[at..];
        let number: String = rest[rest.find("{ ").expect("{") + 2..]
            .trim_start_matches(['{', ' ', '\n'])
            .chars()
            .take_while(|c| *c != 'f')
            .collect();
        let value: f64 = number.parse().expect("a float");
        assert!(
            (value - first).abs() <= 1e-6 * first.abs().max(1e-3),
            "{name} {value} {first}"
        );
    }
    let yaml = export("kalibr", "imu.yaml");
    assert_eq!(yaml, export("kalibr", "imu2.yaml"));
    let mut keys = std::collections::BTreeMap::new();
    for line in yaml.lines().filter(|l| !l.starts_with('#')) {
        let (key, value) = line.split_once(": ").expect("key: value");
        let value = value.split("  #").next().expect("value").trim();
        keys.insert(key.to_owned(), value.to_owned());
    }
    for key in [
        "accelerometer_noise_density",
        "accelerometer_random_walk",
        "gyroscope_noise_density",
        "gyroscope_random_walk",
        "update_rate",
    ] {
        let value: f64 = keys[key]
            .parse()
            .unwrap_or_else(|_| panic!("{key}: {yaml}"));
        assert!(value.is_finite() && value > 0.0, "{key} {value}");
        // YAML 1.1 (`PyYAML`) reads a float only with a point and a signed exponent.
        assert!(
            keys[key].contains('.') && keys[key].contains(['+', '-']),
            "{key}"
        );
    }
    assert_eq!(keys["rostopic"], "/imu0");
    assert!((keys["update_rate"].parse::<f64>().expect("f64") - 100.0).abs() < 1e-6);
    let density: f64 = keys["gyroscope_noise_density"].parse().expect("f64");
    assert!((density / gyro_density - 1.0).abs() < 1e-5);
    assert!(keys["imulab_gyro_matrix"].starts_with('['));
}

#[test]
fn two_recordings_of_the_same_imu_make_one_calibration() {
    // One session cut in two in the middle of a still attitude (the 9th, held from 61.5 s):
    // both halves start still, as a new recording must.
    let (file, config) = guided("whole.csv", 16, 2);
    let text = std::fs::read_to_string(&file).expect("read");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let (mut first, mut second) = (format!("{header}\n"), format!("{header}\n"));
    for line in lines {
        let t: f64 = line.split(',').next().expect("time").parse().expect("time");
        let part = if t < 62.0 { &mut first } else { &mut second };
        part.push_str(line);
        part.push('\n');
    }
    let (a, b) = (temp_path("first.csv"), temp_path("second.csv"));
    std::fs::write(&a, first).expect("write");
    std::fs::write(&b, second).expect("write");
    let json = ok(&calibrate(&[&a, &b], &["--json"]));
    let v: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    assert_eq!(v["recordings"], 2);
    assert_eq!(v["still_poses"], 17);
    check_truth(&json, &config, "two halves of seed 2");
}

/// A noise-free session turned only about the body's x and y axes: `poses` still attitudes.
fn turned_about_x_and_y(poses: usize) -> Vec<ImuSample> {
    let rate_hz = 100.0;
    let (rest, turn, hold) = (3.0, 2.5, 4.5);
    let total = rest + poses as f64 * (turn + hold);
    let mut q = UnitQuaternion::identity();
    let gravity_ned = Vector3::new(0.0, 0.0, -imulab_core::STANDARD_GRAVITY_M_PER_S2);
    let mut samples = Vec::new();
    let n = (total * rate_hz) as usize;
    for k in 0..n {
        let t = k as f64 / rate_hz;
        let since = t - rest;
        let w = if since > 0.0 && since % (turn + hold) < turn {
            let pose = (since / (turn + hold)) as usize;
            let phase = since % (turn + hold) / turn;
            // 60° or −80° about x or y, alternately, with a smooth rate.
            let angle = if pose.is_multiple_of(2) {
                60f64
            } else {
                -80f64
            }
            .to_radians();
            let axis = if pose % 4 < 2 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            axis * angle / turn * (1.0 - (std::f64::consts::TAU * phase).cos())
        } else {
            Vector3::zeros()
        };
        if k > 0 {
            q *= UnitQuaternion::from_scaled_axis(w / rate_hz);
        }
        samples.push(ImuSample {
            time_secs: t,
            gyro_rad_per_s: Some(w),
            accel_m_per_s2: Some(q.inverse_transform_vector(&-gravity_ned)),
            mag_ut: None,
        });
    }
    samples
}

#[test]
fn too_few_attitudes_and_an_axis_not_turned_are_refused_with_the_reason() {
    let (few, _) = guided("few.csv", 6, 3);
    let out = calibrate(&[&few], &[]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("7 still attitudes found, at least 9 are needed"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");

    let file = temp_path("no_z.csv");
    let csv = xio_csv_string(&turned_about_x_and_y(12), &CsvWriteOptions::default());
    std::fs::write(&file, csv).expect("write");
    let out = calibrate(&[&file], &["--json"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("about its z axis") && err.contains("turn it about z too"),
        "{err}"
    );
    assert!(out.stdout.is_empty());

    let out = calibrate(&[&few], &["--export", "yaml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("json, c-header, kalibr"));
}

/// The orientations `imulab fuse --no-mag` writes, with `extra` arguments.
fn fuse(file: &Path, extra: &[&str]) -> Vec<UnitQuaternion<f64>> {
    let csv = ok(&imulab()
        .arg("fuse")
        .arg(file)
        .arg("--no-mag")
        .args(extra)
        .output()
        .expect("runs"));
    csv.lines()
        .skip(1)
        .map(|line| {
            let v: Vec<f64> = line
                .split(',')
                .map(|x| x.parse().expect("number"))
                .collect();
            UnitQuaternion::from_quaternion(Quaternion::new(v[1], v[2], v[3], v[4]))
        })
        .collect()
}

/// Mean angle between the estimate and the truth, degrees, the heading a 6D filter cannot
/// know taken from the first sample.
fn mean_error_deg(est: &[UnitQuaternion<f64>], truth: &[UnitQuaternion<f64>]) -> f64 {
    assert_eq!(est.len(), truth.len());
    let offset = est[0] * truth[0].inverse();
    let sum: f64 = est
        .iter()
        .zip(truth)
        .map(|(e, t)| e.angle_to(&(offset * t)).to_degrees())
        .sum();
    sum / est.len() as f64
}

#[test]
fn a_learnt_imu_calibration_makes_fusion_closer_to_the_truth() {
    // The same part (its errors are drawn from the random seed) in a guided session and in a
    // minute of the demo's hand-held motion.
    let session = mpu6050("fuse_session.csv", 5, Some(16), None);
    let moving = mpu6050("moving.csv", 5, None, Some(60.0));
    simulated(&session);
    let config = simulated(&moving);
    let cal = temp_path("fuse_cal.json");
    ok(&imulab()
        .arg("calibrate-imu")
        .arg(&session.out)
        .args(["--export", "json", "--out"])
        .arg(&cal)
        .output()
        .expect("runs"));

    let truth = imulab_core::sim::simulate(&config)
        .expect("simulates")
        .truth
        .earth_from_body;
    let raw = mean_error_deg(&fuse(&moving.out, &[]), &truth);
    let calibrated = mean_error_deg(
        &fuse(&moving.out, &["--imu-cal", cal.to_str().expect("path")]),
        &truth,
    );
    println!(
        "scale error {:?}; mean 6D error raw {raw:.3}°, calibrated {calibrated:.3}°",
        config.gyro_scale_error
    );
    // Measured: 3.07° raw, 1.50° calibrated.
    assert!(
        calibrated < 0.6 * raw,
        "raw {raw}°, calibrated {calibrated}°"
    );

    // A file that is not a calibration is refused with the reason, nothing fused.
    let out = imulab()
        .arg("fuse")
        .arg(&moving.out)
        .arg("--imu-cal")
        .arg(&moving.out)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("not an imulab IMU calibration"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn a_recording_that_is_not_a_guided_session_calibrates_the_gyro_from_its_motion() {
    // Three minutes of the demo's motion of an MPU-6050 (its errors drawn from the random seed).
    let moving = mpu6050("recording_method.csv", 7, None, Some(180.0));
    let config = simulated(&moving);
    let out = calibrate(&[&moving.out], &["--json"]);
    let json = ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("method: recording (not a guided session"),
        "{err}"
    );
    let doc: serde_json::Value = serde_json::from_str(&json).expect("JSON");
    assert_eq!(doc["method"], "recording");
    assert_eq!(doc["accel_estimated"], false);
    // By default the per-axis scales only, each with its reason.
    assert_eq!(doc["gyro_cross_axis_fitted"], false);
    assert!(
        (0..3).all(|i| doc["gyro_axes"][i] == "fitted"),
        "{}",
        doc["gyro_axes"]
    );
    let cal = parse_json(&json).expect("reads back");
    assert_eq!(cal.accel_matrix, nalgebra::Matrix3::identity());
    assert!(cal.gyro_matrix[(0, 1)].abs() < f64::EPSILON);
    // The part has ±2 % cross-axis errors, which only `--cross-axis` fits: its scales are
    // checked against the truth with it.
    let json = ok(&calibrate(&[&moving.out], &["--json", "--cross-axis"]));
    let cal = parse_json(&json).expect("reads back");
    let s_g = truth::sensitivity(&config.gyro_scale_error, &config.gyro_cross_axis);
    let truth_g = s_g.try_inverse().expect("invertible");
    let scale_err = (0..3)
        .map(|i| (cal.gyro_matrix[(i, i)] / truth_g[(i, i)] - 1.0).abs())
        .fold(0.0, f64::max);
    println!(
        "recording method: largest gyro scale error {:.3} %",
        scale_err * 100.0
    );
    // The accelerometer's own errors (±3 % scale, ±2 % cross-axis, not calibrated by this
    // method) bend the gravity directions. Measured: 0.258 %.
    assert!(scale_err < 0.006, "{scale_err}");

    // The summary names the method and says the accelerometer is not estimated.
    let text = ok(&calibrate(&[&moving.out], &["--method", "recording"]));
    assert!(text.contains("accelerometer: not estimated"), "{text}");
    assert!(text.contains("z scale: fitted"), "{text}");
    let out = calibrate(&[&moving.out], &["--method", "sideways"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("use guided or recording"));
}
