//! Mahony on real recordings with optical ground truth (BROAD, `../shared/data/broad/`): an
//! independent check of the conventions (accelerometer sign, NED, magnetometer reference) that a
//! simulator written with the same conventions could not catch. Skips with a notice when the
//! data is absent. Metrics as in BROAD (see `../shared/data/README.md`).

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::filter::{Mahony, MahonyParams, run_filter};
use imulab_core::formats::ImuSample;
use imulab_core::rotation::{quat_from_matrix, quat_from_wxyz};
use nalgebra::{UnitQuaternion, Vector3};
use std::io::Read;
use std::path::PathBuf;

mod shared_data;

/// `../shared/data/broad` (see `shared_data` for what happens when it is absent).
fn broad_dir() -> Option<PathBuf> {
    shared_data::data_path("broad")
}

fn read_gz(path: &PathBuf) -> String {
    let bytes = std::fs::read(path).expect("readable");
    let mut text = String::new();
    flate2::read::GzDecoder::new(&bytes[..])
        .read_to_string(&mut text)
        .expect("gzip");
    text
}

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|f| f.trim().parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// Minimal reader of the x-io layout (the project's parser is tested in `formats_*.rs`).
fn read_imu(path: &PathBuf) -> Vec<ImuSample> {
    rows(&read_gz(path))
        .into_iter()
        .map(|v| ImuSample {
            time_secs: v[0],
            gyro_rad_per_s: Some(Vector3::new(v[1], v[2], v[3]).map(f64::to_radians)),
            accel_m_per_s2: Some(Vector3::new(v[4], v[5], v[6]) * STANDARD_GRAVITY_M_PER_S2),
            mag_ut: Some(Vector3::new(v[7], v[8], v[9])),
        })
        .collect()
}

/// Truth `enu_from_body` per sample (None where markers were lost) and the movement flag.
fn read_truth(path: &PathBuf) -> Vec<(Option<UnitQuaternion<f64>>, bool)> {
    rows(&read_gz(path))
        .into_iter()
        .map(|v| {
            let q = v[1..5]
                .iter()
                .all(|x| x.is_finite())
                .then(|| quat_from_wxyz([v[1], v[2], v[3], v[4]]));
            (q, v[5] > 0.5)
        })
        .collect()
}

struct Errors {
    inclination_rms_deg: f64,
    total_rms_deg: f64,
}

/// BROAD's metrics over the movement phase: `q_e = q_est ⊗ q_ref⁻¹` in ENU.
fn score(est_ned: &[UnitQuaternion<f64>], truth: &[(Option<UnitQuaternion<f64>>, bool)]) -> Errors {
    // enu_from_ned: swaps x and y and flips z (a 180° rotation about (1, 1, 0)/√2).
    let enu_from_ned = quat_from_matrix(&[[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]);
    let (mut inc, mut tot, mut n) = (0.0, 0.0, 0usize);
    for (q_ned, (q_ref, moving)) in est_ned.iter().zip(truth) {
        let (Some(q_ref), true) = (q_ref, *moving) else {
            continue;
        };
        let q_est = enu_from_ned * q_ned;
        let e = q_est * q_ref.inverse();
        let (w, z) = (e.w, e.k);
        let inclination = 2.0 * (w * w + z * z).sqrt().min(1.0).acos();
        let total = 2.0 * w.abs().min(1.0).acos();
        inc += inclination * inclination;
        tot += total * total;
        n += 1;
    }
    Errors {
        inclination_rms_deg: (inc / n as f64).sqrt().to_degrees(),
        total_rms_deg: (tot / n as f64).sqrt().to_degrees(),
    }
}

#[test]
fn mahony_on_broad_undisturbed_trials() {
    let Some(dir) = broad_dir() else {
        return;
    };
    for trial in [
        "01_undisturbed_slow_rotation_A",
        "06_undisturbed_fast_rotation_A",
    ] {
        let samples = read_imu(&dir.join(format!("{trial}.csv.gz")));
        let truth = read_truth(&dir.join(format!("{trial}.truth.csv.gz")));
        assert_eq!(samples.len(), truth.len());
        let est9 = run_filter(&mut Mahony::default(), &samples);
        let mut six = Mahony::new(MahonyParams {
            use_mag: false,
            ..MahonyParams::default()
        })
        .expect("valid");
        let est6 = run_filter(&mut six, &samples);
        let (e9, e6) = (score(&est9, &truth), score(&est6, &truth));
        println!(
            "BROAD {trial}: 9D total RMS {:.2}°, inclination {:.2}°; 6D inclination {:.2}°",
            e9.total_rms_deg, e9.inclination_rms_deg, e6.inclination_rms_deg
        );
        // Lenient bounds: a convention error (sign of gravity, NED vs ENU, mag reference) gives
        // tens of degrees; a correct basic filter stays at a few degrees.
        assert!(
            e6.inclination_rms_deg < 5.0,
            "6D inclination {}",
            e6.inclination_rms_deg
        );
        assert!(
            e9.inclination_rms_deg < 5.0,
            "9D inclination {}",
            e9.inclination_rms_deg
        );
        assert!(e9.total_rms_deg < 8.0, "9D total {}", e9.total_rms_deg);
    }
}
