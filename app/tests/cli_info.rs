//! The `imulab` command line: `info` on real and generated files, errors, `--help`.

mod common;

use std::process::Command;

fn imulab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
}

fn info_json(path: &std::path::Path) -> serde_json::Value {
    let out = imulab().arg("info").arg(path).output().expect("runs");
    assert!(
        out.status.success(),
        "imulab info {} failed: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn temp_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write temp file");
    path
}

#[test]
fn info_counts_samples_of_the_real_recordings() {
    let Some(data) = common::shared_data() else {
        return;
    };
    for (file, samples) in [
        ("real/xio_fusion_sensor_data.csv", 13_514),
        ("real/vqf_tests_imu_data.csv", 13_500),
    ] {
        let json = info_json(&data.join(file));
        assert_eq!(json["samples"], samples, "{file}: {json}");
        assert_eq!(json["format"], "xio_csv", "{file}");
        assert_eq!(json["sensors"]["gyro"], true, "{file}");
        assert_eq!(json["sensors"]["accel"], true, "{file}");
        assert_eq!(json["sensors"]["mag"], true, "{file}");
    }
    let json = info_json(&data.join("real/vqf_tests_imu_data.csv"));
    let rate = json["rate_hz"].as_f64().expect("rate");
    assert!((rate - 285.714).abs() < 0.5, "rate {rate}");
}

#[test]
fn info_reports_a_generated_file_exactly() {
    let path = temp_file("gen.csv", common::xio_csv(1234, 200.0, 10.0).as_bytes());
    let json = info_json(&path);
    assert_eq!(json["samples"], 1234, "{json}");
    let rate = json["rate_hz"].as_f64().expect("rate");
    assert!((rate - 200.0).abs() < 0.01, "rate {rate}");
    let duration = json["duration_secs"].as_f64().expect("duration");
    assert!(
        (duration - 1233.0 / 200.0).abs() < 1e-6,
        "duration {duration}"
    );
}

fn assert_one_line_error(args: &[&std::ffi::OsStr]) {
    let out = imulab().args(args).output().expect("runs");
    assert!(!out.status.success(), "should fail: {args:?}");
    assert!(out.stdout.is_empty(), "nothing on stdout");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr:?}");
    assert!(stderr.contains("error"), "{stderr}");
}

#[test]
fn missing_file_is_a_one_line_error() {
    let missing = std::env::temp_dir().join("imulab-definitely-missing.csv");
    assert_one_line_error(&["info".as_ref(), missing.as_os_str()]);
}

#[test]
fn garbage_is_a_one_line_error() {
    let path = temp_file("garbage.bin", &common::garbage());
    assert_one_line_error(&["info".as_ref(), path.as_os_str()]);
    let empty = temp_file("empty.csv", b"");
    assert_one_line_error(&["info".as_ref(), empty.as_os_str()]);
}

#[test]
fn every_command_has_help() {
    for args in [
        &["--help"][..],
        &["info", "--help"],
        &["simulate", "--help"],
    ] {
        let out = imulab().args(args).output().expect("runs");
        assert!(out.status.success(), "{args:?}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains("Usage"), "{args:?}: {text}");
    }
}
