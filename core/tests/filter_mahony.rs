//! Mahony filter on simulated data with known truth.

use imulab_core::filter::{
    FilterStats, Mahony, MahonyParams, OrientationFilter, initial_earth_from_body, run_filter,
};
use imulab_core::formats::ImuSample;
use imulab_core::rotation::{quat_from_ypr, ypr_from_quat};
use imulab_core::sim::{RestPeriod, SimConfig, SimOutput, demo_config, simulate};
use nalgebra::{UnitQuaternion, Vector3};

const BIAS: Vector3<f64> = Vector3::new(0.01, -0.02, 0.015); // rad/s: 0.57, −1.15, 0.86 °/s

/// A 300 s noisy recording with a known gyro bias, no magnetic distortion.
fn biased_recording_config(seed: u64) -> SimConfig {
    SimConfig {
        duration_secs: 300.0,
        seed,
        gyro_bias_rad_per_s: BIAS,
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        ..SimConfig::default()
    }
}

fn biased_recording(seed: u64) -> SimOutput {
    simulate(&biased_recording_config(seed)).expect("valid config")
}

/// Total angle between estimate and truth, degrees.
fn total_error_deg(est: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> f64 {
    est.angle_to(truth).to_degrees()
}

/// Inclination (tilt) error, degrees: angle between estimated and true "down" in the body frame.
fn tilt_error_deg(est: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> f64 {
    let down = Vector3::z();
    (est.inverse() * down)
        .angle(&(truth.inverse() * down))
        .to_degrees()
}

struct Summary {
    rms_deg: f64,
    max_deg: f64,
}

fn summarise(errors: impl Iterator<Item = f64>) -> Summary {
    let v: Vec<f64> = errors.collect();
    let rms_deg = (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt();
    let max_deg = v.iter().copied().fold(0.0, f64::max);
    Summary { rms_deg, max_deg }
}

#[test]
fn nine_d_converges_to_truth_and_learns_the_bias() {
    for seed in [1u64, 2, 3] {
        let out = biased_recording(seed);
        let mut f = Mahony::default();
        let est = run_filter(&mut f, &out.samples);
        let steady = out.samples.len() - 10_000; // last 100 s
        let s = summarise(
            (steady..est.len()).map(|k| total_error_deg(&est[k], &out.truth.earth_from_body[k])),
        );
        let bias_err = (f.gyro_bias_estimate_rad_per_s() - BIAS)
            .norm()
            .to_degrees();
        println!(
            "9D seed {seed}: steady-state error RMS {:.3}° max {:.3}°, bias error {:.4} °/s",
            s.rms_deg, s.max_deg, bias_err
        );
        assert!(s.rms_deg < 0.1 && s.max_deg < 0.3, "9D error too large");
        assert!(bias_err < 0.02, "bias error {bias_err} °/s");
        assert_eq!(f.stats().skipped_non_finite, 0);
    }
}

#[test]
fn six_d_converges_in_tilt() {
    for seed in [1u64, 2, 3] {
        let out = biased_recording(seed);
        let mut f = Mahony::new(MahonyParams {
            use_mag: false,
            ..MahonyParams::default()
        })
        .expect("valid params");
        let est = run_filter(&mut f, &out.samples);
        let steady = out.samples.len() - 10_000;
        let s = summarise(
            (steady..est.len()).map(|k| tilt_error_deg(&est[k], &out.truth.earth_from_body[k])),
        );
        let bias_err = (f.gyro_bias_estimate_rad_per_s() - BIAS)
            .norm()
            .to_degrees();
        println!(
            "6D seed {seed}: steady-state tilt error RMS {:.3}° max {:.3}°, bias error {:.4} °/s",
            s.rms_deg, s.max_deg, bias_err
        );
        assert!(
            s.rms_deg < 0.06 && s.max_deg < 0.2,
            "6D tilt error too large"
        );
        assert!(bias_err < 0.03, "bias error {bias_err} °/s");
    }
}

#[test]
fn demo_recording_with_true_calibration() {
    // What the app shows: the demo, magnetometer calibrated with the true hard/soft iron.
    let out = simulate(&demo_config()).expect("valid");
    let t = &out.truth;
    let samples: Vec<ImuSample> = out
        .samples
        .iter()
        .map(|s| ImuSample {
            mag_ut: s.mag_ut.map(|m| t.soft_iron * (m - t.hard_iron_ut)),
            ..*s
        })
        .collect();
    let mut f = Mahony::default();
    let est = run_filter(&mut f, &samples);
    let all = summarise((0..est.len()).map(|k| total_error_deg(&est[k], &t.earth_from_body[k])));
    let last =
        summarise((4000..est.len()).map(|k| total_error_deg(&est[k], &t.earth_from_body[k])));
    println!(
        "demo 9D: whole run RMS {:.3}° max {:.3}°; last 20 s RMS {:.3}° max {:.3}°",
        all.rms_deg, all.max_deg, last.rms_deg, last.max_deg
    );
    assert!(
        all.max_deg < 2.0 && last.rms_deg < 0.3,
        "demo error too large"
    );
    // Uncalibrated mag (hard iron 12, −8, 25 µT) gives a visibly worse heading.
    let raw = run_filter(&mut Mahony::default(), &out.samples);
    let raw_err =
        summarise((4000..raw.len()).map(|k| total_error_deg(&raw[k], &t.earth_from_body[k])));
    println!(
        "demo 9D with raw (uncalibrated) mag: last 20 s RMS {:.2}°",
        raw_err.rms_deg
    );
    assert!(raw_err.rms_deg > 3.0 * last.rms_deg);
}

#[test]
fn non_finite_samples_are_skipped_and_counted() {
    let out = biased_recording(4);
    let mut samples = out.samples.clone();
    let (mut n_gyro, mut n_accel, mut n_mag) = (0u64, 0u64, 0u64);
    for (k, s) in samples.iter_mut().enumerate() {
        if k % 97 == 50 {
            s.gyro_rad_per_s = Some(Vector3::new(f64::NAN, 0.0, 0.0));
            n_gyro += 1;
        } else if k % 89 == 7 {
            s.accel_m_per_s2 = Some(Vector3::new(0.0, f64::INFINITY, 0.0));
            n_accel += 1;
        } else if k % 83 == 3 {
            s.mag_ut = Some(Vector3::new(f64::NAN, f64::NAN, f64::NAN));
            n_mag += 1;
        }
    }
    let mut f = Mahony::default();
    let est = run_filter(&mut f, &samples);
    let st = f.stats();
    assert_eq!(
        st,
        FilterStats {
            updates: samples.len() as u64 - n_gyro,
            skipped_non_finite: n_gyro,
            skipped_bad_dt: 0,
            rejected_accel: n_accel,
            rejected_mag: n_mag,
        }
    );
    assert!(est.iter().all(|q| q.coords.iter().all(|x| x.is_finite())));
    // At a dropped sample the estimate holds still while the truth moves on by |ω|·dt (up to
    // 0.6° here); the next good sample catches up. Judge the samples that were used.
    let steady = samples.len() - 10_000;
    let s = summarise(
        (steady..est.len())
            .filter(|k| k % 97 != 50)
            .map(|k| total_error_deg(&est[k], &out.truth.earth_from_body[k])),
    );
    println!(
        "9D with {n_gyro} NaN gyro samples: RMS {:.3}° max {:.3}°",
        s.rms_deg, s.max_deg
    );
    assert!(s.rms_deg < 0.1 && s.max_deg < 0.3);
}

#[test]
fn bad_dt_is_skipped_and_counted() {
    let mut f = Mahony::default();
    let a = Some(Vector3::new(0.0, 0.0, -9.81));
    f.update(0.0, Vector3::zeros(), a, None); // initialises
    let q0 = f.earth_from_body();
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, 5.0] {
        f.update(dt, Vector3::new(1.0, 0.0, 0.0), a, None);
    }
    assert_eq!(f.stats().skipped_bad_dt, 5);
    assert_eq!(f.stats().updates, 1);
    assert_eq!(f.earth_from_body(), q0);
    f.reset();
    assert!(!f.state().initialised);
    assert_eq!(f.stats(), FilterStats::default());
}

#[test]
fn static_start_initialises_from_accel_and_mag() {
    let truth = quat_from_ypr(-2.0, 0.5, 2.5);
    let out = simulate(&SimConfig {
        duration_secs: 60.0,
        initial_earth_from_body: truth,
        motion: imulab_core::sim::MotionConfig {
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 100.0,
            }],
            ..Default::default()
        },
        gyro_bias_rad_per_s: BIAS,
        ..SimConfig::default()
    })
    .expect("valid");
    let mut f = Mahony::default();
    let est = run_filter(&mut f, &out.samples);
    let first = total_error_deg(&est[0], &truth);
    let all = summarise(est.iter().map(|q| total_error_deg(q, &truth)));
    let last = summarise(est[5000..].iter().map(|q| total_error_deg(q, &truth)));
    let bias_over_kp_deg = BIAS.norm().to_degrees() / f.params().kp_per_s;
    println!(
        "static start: first-sample error {first:.3}°, max over 60 s {:.3}° (|bias|/kp = {bias_over_kp_deg:.2}°), last 10 s RMS {:.3}°",
        all.max_deg, last.rms_deg
    );
    // One noisy sample: accel noise 0.02 m/s² and mag noise 0.2 µT give a few tenths of a degree.
    assert!(first < 1.0);
    // Until the integral has learnt the bias, the proportional term holds the error near
    // |bias|/kp; then it goes back to the noise level.
    assert!(all.max_deg < bias_over_kp_deg + 0.5);
    assert!(last.rms_deg < 0.3);
}

#[test]
fn triad_is_exact_on_noise_free_samples() {
    let out = simulate(&SimConfig::ideal()).expect("valid");
    let mut worst = 0.0_f64;
    for (s, q) in out.samples.iter().zip(&out.truth.earth_from_body) {
        let est = initial_earth_from_body(s.accel_m_per_s2.expect("a"), s.mag_ut).expect("usable");
        worst = worst.max(est.angle_to(q));
    }
    assert!(worst < 1e-12, "TRIAD error {worst} rad");
    // Degenerate input: no panic, a documented answer.
    assert!(initial_earth_from_body(Vector3::zeros(), None).is_none());
    assert!(initial_earth_from_body(Vector3::new(f64::NAN, 0.0, 1.0), None).is_none());
    let tilt_only = initial_earth_from_body(
        Vector3::new(0.0, 0.0, -9.8),
        Some(Vector3::new(0.0, 0.0, 40.0)),
    )
    .expect("accel usable");
    assert!(
        tilt_only.angle() < 1e-12,
        "mag parallel to gravity: heading 0"
    );
}

#[test]
fn invalid_params_are_errors() {
    for p in [
        MahonyParams {
            kp_per_s: -1.0,
            ..MahonyParams::default()
        },
        MahonyParams {
            ki_per_s2: f64::NAN,
            ..MahonyParams::default()
        },
        MahonyParams {
            max_dt_secs: 0.0,
            ..MahonyParams::default()
        },
    ] {
        assert!(Mahony::new(p).is_err());
    }
}

#[test]
fn sample_and_hold_mag_and_jitter_are_tolerated() {
    let out = simulate(&SimConfig {
        mag_rate_hz: Some(20.0),
        timestamp_jitter_secs: 0.002,
        ..biased_recording_config(5)
    })
    .expect("valid");
    let mut f = Mahony::default();
    let est = run_filter(&mut f, &out.samples);
    let steady = out.samples.len() - 10_000;
    let s = summarise(
        (steady..est.len()).map(|k| total_error_deg(&est[k], &out.truth.earth_from_body[k])),
    );
    println!(
        "9D, mag at 20 Hz sample-and-hold, 2 ms jitter: RMS {:.3}° max {:.3}°",
        s.rms_deg, s.max_deg
    );
    assert!(s.rms_deg < 0.15 && s.max_deg < 0.4);
    // Without the repeat detection the stale field costs about a degree.
    let mut naive = Mahony::new(MahonyParams {
        ignore_repeated_mag: false,
        ..MahonyParams::default()
    })
    .expect("valid params");
    let est = run_filter(&mut naive, &out.samples);
    let n = summarise(
        (steady..est.len()).map(|k| total_error_deg(&est[k], &out.truth.earth_from_body[k])),
    );
    println!(
        "  same without repeat detection: RMS {:.3}° max {:.3}°",
        n.rms_deg, n.max_deg
    );
    assert!(n.rms_deg > 5.0 * s.rms_deg);
}

#[test]
fn repeated_mag_is_used_when_still() {
    // A noise-free still device repeats the very same mag reading; with a gyro bias about the
    // vertical the heading must still be held by the magnetometer.
    let truth = quat_from_ypr(1.0, 0.1, -0.2);
    let out = simulate(&SimConfig {
        duration_secs: 60.0,
        initial_earth_from_body: truth,
        gyro_bias_rad_per_s: Vector3::new(0.0, 0.0, 0.01),
        motion: imulab_core::sim::MotionConfig {
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 100.0,
            }],
            ..Default::default()
        },
        ..SimConfig::ideal()
    })
    .expect("valid");
    let mut f = Mahony::default();
    let est = run_filter(&mut f, &out.samples);
    let last = total_error_deg(est.last().expect("samples"), &truth);
    println!("still, noise-free repeated mag, 0.57 °/s yaw bias: error after 60 s {last:.3}°");
    assert!(last < 0.2);
}

/// A still, level body whose magnetometer reading turns by `turn_rad` about the vertical
/// after 1 s (as if the body had yawed by `turn_rad` without the gyro seeing it), in a field of
/// 50 µT dipping `dip_rad` below the horizontal; 100 Hz for `secs` seconds.
fn still_body_with_a_turned_field(dip_rad: f64, turn_rad: f64, secs: f64) -> Vec<ImuSample> {
    let field = |yaw: f64| {
        // Body frame of a level body at heading `yaw`: Rz(yaw)ᵀ·(B·cos dip, 0, B·sin dip) (NED).
        Vector3::new(yaw.cos(), -yaw.sin(), 0.0) * (50.0 * dip_rad.cos())
            + Vector3::z() * (50.0 * dip_rad.sin())
    };
    let count = (secs * 100.0) as usize;
    (0..count)
        .map(|k| {
            let time_secs = k as f64 * 0.01;
            ImuSample {
                time_secs,
                gyro_rad_per_s: Some(Vector3::zeros()),
                accel_m_per_s2: Some(Vector3::new(0.0, 0.0, -9.806_65)),
                mag_ut: Some(field(if time_secs < 1.0 { 0.0 } else { turn_rad })),
            }
        })
        .collect()
}

/// The heading (degrees) after 60 s of [`still_body_with_a_turned_field`].
fn final_heading_deg(params: MahonyParams, dip_rad: f64, turn_rad: f64) -> f64 {
    let samples = still_body_with_a_turned_field(dip_rad, turn_rad, 60.0);
    let mut f = Mahony::new(MahonyParams {
        // A synthetic field is exactly constant; real readings repeat only when stale.
        ignore_repeated_mag: false,
        ..params
    })
    .expect("valid parameters");
    let est = run_filter(&mut f, &samples);
    ypr_from_quat(est.last().expect("samples"))
        .yaw_rad
        .to_degrees()
}

#[test]
fn heading_follows_the_field_down_to_a_tenth_of_it_horizontal() {
    // The heading correction is skipped only where the horizontal field is under a tenth of
    // the field (within 5.7° of a magnetic pole): at a dip of 80° (17 % horizontal, high
    // Arctic) it still pulls the heading to the field's; at 86° (7 %) it leaves it alone.
    let turn = 30_f64.to_radians();
    for (dip_deg, expected_yaw_deg) in [(80.0, 30.0), (86.0, 0.0)] {
        let yaw_deg = final_heading_deg(MahonyParams::default(), f64::to_radians(dip_deg), turn);
        println!("dip {dip_deg}°: heading {yaw_deg:.3}° (field's {expected_yaw_deg}°)");
        assert!(
            (yaw_deg - expected_yaw_deg).abs() < 0.5,
            "dip {dip_deg}°: heading {yaw_deg}°, expected {expected_yaw_deg}°"
        );
    }
}

#[test]
fn the_published_form_follows_a_field_turned_a_quarter_turn() {
    // The published form's reference direction b = (√(h_x² + h_y²), 0, h_z) is the field's
    // horizontal and vertical parts in the earth frame: it pulls the heading to the field's from
    // any start, here a field turned 90° (the horizontal field along the estimate's y axis).
    let params = MahonyParams {
        reference_form: true,
        // No gyro bias to learn: without the integral the heading settles within 60 s
        // (time constant 1/(k_p·cos²(dip)) = 4 s).
        ki_per_s2: 0.0,
        ..MahonyParams::default()
    };
    let yaw_deg = final_heading_deg(params, 60_f64.to_radians(), 90_f64.to_radians());
    println!("published form: heading {yaw_deg:.3}° (field's 90°)");
    assert!((yaw_deg - 90.0).abs() < 0.5, "heading {yaw_deg}°");
}

#[test]
fn the_published_form_cancels_a_gyro_bias_with_its_integral() {
    // ω = ω_gyro + k_p·e + ∫k_i·e: the integral converges to −bias and the tilt error to zero
    // (the slow root of s² + k_p·s + k_i, 19 s at the defaults; 120 s is six of them). A still,
    // level body whose gyro reads a bias about x and y (z is not observable without the
    // magnetometer).
    let bias = Vector3::new(0.01, -0.02, 0.0);
    let samples: Vec<ImuSample> = (0..12_000)
        .map(|k| ImuSample {
            time_secs: f64::from(k) * 0.01,
            gyro_rad_per_s: Some(bias),
            accel_m_per_s2: Some(Vector3::new(0.0, 0.0, -9.806_65)),
            mag_ut: None,
        })
        .collect();
    let mut f = Mahony::new(MahonyParams {
        reference_form: true,
        ..MahonyParams::default()
    })
    .expect("valid parameters");
    let est = run_filter(&mut f, &samples);
    let error = tilt_error_deg(est.last().expect("samples"), &UnitQuaternion::identity());
    println!("published form: tilt error {error:.4}° after 120 s");
    assert!(error < 0.1, "tilt error {error}°");
}
