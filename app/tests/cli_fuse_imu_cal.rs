//! `imulab fuse --imu-cal`: a calibration learnt by `imulab calibrate-imu` from a guided
//! session, applied to another recording of the same simulated IMU (an MPU-6050's scale and
//! cross-axis errors of up to 3 %), makes the 6D orientation closer to the simulator's truth.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use imulab_app::cli::simulate::{SimulateArgs, config};
use nalgebra::{Quaternion, UnitQuaternion};

fn imulab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imulab"))
}

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("imulab-fuse-imucal-{}", std::process::id()));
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

fn simulate(args: &SimulateArgs) {
    let mut command = imulab();
    command.arg("simulate").args(["--grade", "mpu6050"]);
    command.args(["--seed", &args.seed.expect("seed").to_string()]);
    if let Some(poses) = args.guided_imu {
        command.args(["--guided-imu", &poses.to_string()]);
    }
    if let Some(seconds) = args.seconds {
        command.args(["--seconds", &seconds.to_string()]);
    }
    ok(&command.arg("--out").arg(&args.out).output().expect("runs"));
}

#[test]
fn a_learnt_imu_calibration_makes_fusion_closer_to_the_truth() {
    // The same part (its errors are drawn from the seed) in a guided session and in a
    // minute of the demo's hand-held motion.
    let session = SimulateArgs {
        seconds: None,
        seed: Some(5),
        rate_hz: None,
        digits: None,
        guided_imu: Some(16),
        grade: Some("mpu6050".to_owned()),
        out: temp_path("session.csv"),
    };
    let moving = SimulateArgs {
        seconds: Some(60.0),
        guided_imu: None,
        out: temp_path("moving.csv"),
        ..session.clone()
    };
    simulate(&session);
    simulate(&moving);
    let cal = temp_path("cal.json");
    ok(&imulab()
        .arg("calibrate-imu")
        .arg(&session.out)
        .args(["--export", "json", "--out"])
        .arg(&cal)
        .output()
        .expect("runs"));

    let config = config(&moving).expect("valid");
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
    assert!(
        calibrated < 0.5 * raw,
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
