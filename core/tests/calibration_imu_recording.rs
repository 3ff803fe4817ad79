//! The recording method of the gyro calibration (`calibration::imu::recording`): gyro bias,
//! scale and cross-axis terms from how gravity and the magnetic field turn in the body frame
//! over any 9D recording, on simulated hand-held motion of a part with a consumer gyro's errors
//! (MPU-6050 grade: scale ±3 %, cross-axis ±2 %, bias 0.8 °/s), against the simulator's truth;
//! its standard deviations against a Monte-Carlo over PRNG seeds; and its refusals.

use imulab_core::calibration::imu::ImuCalibMethod;
use imulab_core::calibration::imu::recording::{
    GyroAxisFit, RecordingCalibError, RecordingCalibOptions, calibrate_gyro_from_recordings,
};
use imulab_core::formats::ImuSample;
use imulab_core::sim::grades::grade;
use imulab_core::sim::{SimConfig, simulate};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Three minutes of continuous motion at 100 Hz, the MPU-6050 grade's gyro errors and noise,
/// an accelerometer without scale or axis errors (the method does not calibrate it, and its
/// errors would bend the gravity directions) and a hard-iron offset.
fn recording(seed: u64) -> (Vec<ImuSample>, SimConfig) {
    let (samples, config, _) = recording_with_bias(seed);
    (samples, config)
}

/// [`recording`] and the gyro bias's mean over it (the bias walks).
fn recording_with_bias(seed: u64) -> (Vec<ImuSample>, SimConfig, Vector3<f64>) {
    simulated(&part(seed))
}

/// The MPU-6050 grade's gyro errors drawn with `seed`, an accelerometer without scale or axis
/// errors, a hard-iron offset, three minutes moved with the same `seed`.
fn part(seed: u64) -> SimConfig {
    let base = SimConfig {
        seed,
        duration_secs: 180.0,
        hard_iron_ut: Vector3::new(12.0, -7.0, 20.0),
        ..SimConfig::default()
    };
    SimConfig {
        accel_scale_error: Vector3::zeros(),
        accel_cross_axis: Matrix3::zeros(),
        accel_bias_m_per_s2: Vector3::zeros(),
        ..grade("mpu6050").expect("a known grade").apply(base)
    }
}

/// A recording of `config` and the gyro bias's mean over it.
fn simulated(config: &SimConfig) -> (Vec<ImuSample>, SimConfig, Vector3<f64>) {
    let config = config.clone();
    let out = simulate(&config).expect("valid config");
    let series = &out.truth.gyro_bias_series_rad_per_s;
    let bias = series.iter().sum::<Vector3<f64>>() / series.len().max(1) as f64;
    (out.samples, config, bias)
}

/// `M_true = S⁻¹`, `S` the simulator's gyro sensitivity `I + diag(scale) + cross`.
fn true_matrix(config: &SimConfig) -> Matrix3<f64> {
    (Matrix3::identity()
        + Matrix3::from_diagonal(&config.gyro_scale_error)
        + config.gyro_cross_axis)
        .try_inverse()
        .expect("invertible")
}

struct Errors {
    scale: Vector3<f64>,
    misalignment_deg: f64,
    bias_deg_per_s: f64,
}

fn errors(
    cal: &imulab_core::calibration::imu::ImuCalibration,
    config: &SimConfig,
    true_bias: &Vector3<f64>,
) -> Errors {
    let truth = true_matrix(config);
    let scale = Vector3::from_fn(|i, _| cal.gyro_matrix[(i, i)] / truth[(i, i)] - 1.0);
    let misalignment_deg = (0..3)
        .flat_map(|i| (0..3).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| {
            (cal.gyro_matrix[(i, j)] / cal.gyro_matrix[(j, j)] - truth[(i, j)] / truth[(j, j)])
                .abs()
                .to_degrees()
        })
        .fold(0.0, f64::max);
    Errors {
        scale,
        misalignment_deg,
        bias_deg_per_s: (cal.gyro_bias_rad_per_s - true_bias).amax().to_degrees(),
    }
}

/// The nine-entry fit (scales and cross-axis terms).
fn full() -> RecordingCalibOptions {
    RecordingCalibOptions {
        cross_axis: true,
        ..RecordingCalibOptions::default()
    }
}

#[test]
fn three_minutes_of_motion_recover_a_consumer_gyros_scale_and_bias() {
    for seed in [1, 2, 3] {
        let (samples, config, bias) = recording_with_bias(seed);
        let cal = calibrate_gyro_from_recordings(&[&samples], &full())
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(matches!(cal.method, ImuCalibMethod::Recording { .. }));
        let e = errors(&cal, &config, &bias);
        println!(
            "seed {seed}: scale errors {:+.4} {:+.4} {:+.4} % (σ {:.4} {:.4} {:.4} %), \
             misalignment {:.4}°, bias {:.4} °/s (σ {:.4}); windows {:?}; true scale errors {:?}",
            e.scale.x * 100.0,
            e.scale.y * 100.0,
            e.scale.z * 100.0,
            cal.gyro_scale_sigma.x * 100.0,
            cal.gyro_scale_sigma.y * 100.0,
            cal.gyro_scale_sigma.z * 100.0,
            e.misalignment_deg,
            e.bias_deg_per_s,
            cal.gyro_bias_sigma_rad_per_s.amax().to_degrees(),
            cal.method,
            config.gyro_scale_error.as_slice(),
        );
        // Measured on seeds 1–3: scale within 0.165 %, misalignment 0.13°, bias 0.052 °/s (the
        // Monte-Carlo's RMS: 0.065 % and 0.028 °/s); asserted at about 2× (bias 4×: a walking
        // bias's mean is what a constant one can be, and the walk differs by seed).
        assert!(e.scale.amax() < 0.003, "seed {seed}: scale {:?}", e.scale);
        assert!(e.misalignment_deg < 0.3, "seed {seed}");
        assert!(e.bias_deg_per_s < 0.2, "seed {seed}");
        assert!(cal.accel_matrix == Matrix3::identity() && cal.accel_scale_sigma.x.is_nan());
    }
}

/// Body-frame readings of a board turned only about its x and y axes (z never turns): rate
/// `(1.2·sin 0.3t, 0.9·cos 0.2t, 0)` rad/s, 100 Hz, no noise.
fn turning_without_z(secs: f64) -> Vec<ImuSample> {
    let field_ned = Vector3::new(20.0, 0.0, 45.0);
    let gravity_up = Vector3::new(0.0, 0.0, -9.81);
    let mut q = UnitQuaternion::identity();
    let dt = 0.01;
    (0..(secs / dt) as usize)
        .map(|k| {
            let t = k as f64 * dt;
            let w = Vector3::new(1.2 * (0.3 * t).sin(), 0.9 * (0.2 * t).cos(), 0.0);
            let s = ImuSample {
                time_secs: t,
                gyro_rad_per_s: Some(w),
                accel_m_per_s2: Some(q.inverse_transform_vector(&gravity_up)),
                mag_ut: Some(q.inverse_transform_vector(&field_ned)),
            };
            q *= UnitQuaternion::from_scaled_axis(w * dt);
            s
        })
        .collect()
}

#[test]
fn a_recording_that_never_turns_about_z_is_refused_naming_z() {
    let samples = turning_without_z(120.0);
    let result = calibrate_gyro_from_recordings(&[&samples], &full());
    match result {
        Err(RecordingCalibError::Unobserved {
            axis, turned_deg, ..
        }) => {
            assert_eq!(axis, "z");
            assert!(turned_deg < 1.0, "{turned_deg}");
        }
        other => panic!("expected z unobserved, got {other:?}"),
    }
}

#[test]
fn a_6d_recording_or_a_short_one_is_refused() {
    let (samples, _) = recording(4);
    let six_d: Vec<ImuSample> = samples
        .iter()
        .map(|s| ImuSample { mag_ut: None, ..*s })
        .collect();
    assert_eq!(
        calibrate_gyro_from_recordings(&[&six_d], &RecordingCalibOptions::default()),
        Err(RecordingCalibError::MissingSensor {
            sensor: "magnetometer"
        })
    );
    let short = &samples[..1000];
    assert!(matches!(
        calibrate_gyro_from_recordings(&[short], &RecordingCalibOptions::default()),
        Err(RecordingCalibError::TooFewWindows { needed: 30, .. })
    ));
}

#[test]
fn odd_input_gives_errors_not_panics() {
    let options = RecordingCalibOptions::default();
    assert!(calibrate_gyro_from_recordings(&[], &options).is_err());
    assert!(calibrate_gyro_from_recordings(&[&[]], &options).is_err());
    let (samples, _) = recording(5);
    let mut bad: Vec<ImuSample> = samples[..3000].to_vec();
    for (k, s) in bad.iter_mut().enumerate() {
        if k % 7 == 0 {
            s.gyro_rad_per_s = Some(Vector3::repeat(f64::NAN));
        }
        if k % 11 == 0 {
            s.time_secs = f64::NAN;
        }
        if k % 13 == 0 {
            s.mag_ut = None;
        }
    }
    let _ = calibrate_gyro_from_recordings(&[&bad], &options);
    let still = vec![
        ImuSample {
            time_secs: 0.0,
            gyro_rad_per_s: Some(Vector3::zeros()),
            accel_m_per_s2: Some(Vector3::new(0.0, 0.0, 9.81)),
            mag_ut: Some(Vector3::new(20.0, 0.0, 40.0)),
        };
        5000
    ];
    let still: Vec<ImuSample> = still
        .iter()
        .enumerate()
        .map(|(k, s)| ImuSample {
            time_secs: k as f64 * 0.01,
            ..*s
        })
        .collect();
    assert!(calibrate_gyro_from_recordings(&[&still], &options).is_err());
    let bad_options = RecordingCalibOptions {
        window_secs: f64::NAN,
        ..options
    };
    assert!(matches!(
        calibrate_gyro_from_recordings(&[&samples], &bad_options),
        Err(RecordingCalibError::InvalidOption {
            name: "window_secs",
            ..
        })
    ));
}

/// The Monte-Carlo over `seeds`: the part of each PRNG seed from `config_of`, calibrated with
/// `options` and checked by `check`; the RMS of the scale and bias errors, pooled over the
/// axes, against the RMS of the σ the fit reports, each ratio asserted within 0.7–1.3.
fn assert_sigma_matches_monte_carlo(
    label: &str,
    seeds: std::ops::Range<u64>,
    config_of: impl Fn(u64) -> SimConfig,
    options: &RecordingCalibOptions,
    check: impl Fn(u64, &imulab_core::calibration::imu::ImuCalibration),
) {
    let (mut err2, mut sig2, mut berr2, mut bsig2, mut n) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for seed in seeds {
        let (samples, config, bias) = simulated(&config_of(seed));
        let cal = calibrate_gyro_from_recordings(&[&samples], options)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        check(seed, &cal);
        let e = errors(&cal, &config, &bias);
        err2 += e.scale.norm_squared();
        sig2 += cal.gyro_scale_sigma.norm_squared();
        berr2 += (cal.gyro_bias_rad_per_s - bias).norm_squared();
        bsig2 += cal.gyro_bias_sigma_rad_per_s.norm_squared();
        n += 3.0;
    }
    let (scale_rms, scale_sigma) = ((err2 / n).sqrt(), (sig2 / n).sqrt());
    let (bias_rms, bias_sigma) = ((berr2 / n).sqrt(), (bsig2 / n).sqrt());
    println!(
        "Monte-Carlo, {label}: scale error RMS {:.4} %, σ {:.4} % (ratio {:.2}); bias error RMS \
         {:.4} °/s, σ {:.4} °/s (ratio {:.2})",
        scale_rms * 100.0,
        scale_sigma * 100.0,
        scale_rms / scale_sigma,
        bias_rms.to_degrees(),
        bias_sigma.to_degrees(),
        bias_rms / bias_sigma
    );
    for (what, ratio) in [
        ("scale", scale_rms / scale_sigma),
        ("bias", bias_rms / bias_sigma),
    ] {
        assert!(
            (0.7..=1.3).contains(&ratio),
            "{label}, {what}: Monte-Carlo RMS / reported σ = {ratio:.2}"
        );
    }
}

/// Thirty PRNG seeds not used to choose the options (the window length was chosen on seeds
/// 100–129), the nine-entry fit.
#[test]
fn the_reported_sigma_matches_a_monte_carlo_over_seeds() {
    assert_sigma_matches_monte_carlo("30 seeds", 200..230, part, &full(), |_, _| {});
}

/// The scales mode (the default): a part without cross-axis errors, so that the diagonal model
/// is the whole truth; thirty PRNG seeds (300–329).
#[test]
fn the_scales_modes_sigma_matches_a_monte_carlo_over_seeds() {
    let config_of = |seed| SimConfig {
        gyro_cross_axis: Matrix3::zeros(),
        ..part(seed)
    };
    let check = |seed: u64, cal: &imulab_core::calibration::imu::ImuCalibration| {
        let ImuCalibMethod::Recording {
            cross_axis, axes, ..
        } = cal.method
        else {
            panic!("seed {seed}: not the recording method");
        };
        assert!(
            !cross_axis && axes.iter().all(|a| a.fitted()),
            "seed {seed}: {axes:?}"
        );
        assert!(cal.gyro_misalignment_sigma_rad.iter().all(|s| s.is_nan()));
        let off_diagonal = (0..3)
            .flat_map(|i| (0..3).filter(move |&j| j != i).map(move |j| (i, j)))
            .all(|(i, j)| cal.gyro_matrix[(i, j)] == 0.0);
        assert!(off_diagonal, "seed {seed}: {}", cal.gyro_matrix);
    };
    let options = RecordingCalibOptions::default();
    assert_sigma_matches_monte_carlo(
        "scales mode, 30 seeds",
        300..330,
        config_of,
        &options,
        check,
    );
}

#[test]
fn the_scales_mode_holds_an_unturned_axis_at_one_and_says_why() {
    let samples = turning_without_z(120.0);
    let cal = calibrate_gyro_from_recordings(&[&samples], &RecordingCalibOptions::default())
        .expect("x and y are observed");
    let ImuCalibMethod::Recording { axes, .. } = cal.method else {
        panic!("not the recording method");
    };
    assert!(axes[0].fitted() && axes[1].fitted(), "{axes:?}");
    assert!(
        matches!(axes[2], GyroAxisFit::NotTurned { turned_deg, .. } if turned_deg < 1.0),
        "{:?}",
        axes[2]
    );
    assert!(axes[2].to_string().starts_with("held at 1: turned only 0°"));
    assert!((cal.gyro_matrix[(2, 2)] - 1.0).abs() < f64::EPSILON);
    assert!(cal.gyro_scale_sigma.z.is_nan());
    // Noise-free readings of a perfect gyro.
    for axis in 0..2 {
        assert!(
            (cal.gyro_matrix[(axis, axis)] - 1.0).abs() < 1e-3,
            "{}",
            cal.gyro_matrix
        );
    }
}

/// The recording method's per-axis report and the recordings' χ²/dof.
fn axes_and_chi2(
    cal: &imulab_core::calibration::imu::ImuCalibration,
) -> ([GyroAxisFit; 3], [f64; 3]) {
    let ImuCalibMethod::Recording {
        axes,
        recordings_chi2_per_dof,
        ..
    } = cal.method
    else {
        panic!("not the recording method");
    };
    (axes, recordings_chi2_per_dof)
}

/// Three recordings of one part (its errors drawn with seed 7, moved with seeds 7, 8, 9) agree
/// within their σ; a fourth of a part whose z scale differs by 3 % does not: the recordings'
/// χ²/dof says so and the z scale is held at 1 for it; with that check off, the pooled z
/// scale's σ is widened by the square root of the χ²/dof, and where that is above
/// `max_scale_sigma` the axis is held at 1 with the χ²/dof in the reason.
#[test]
fn recordings_that_disagree_beyond_their_sigma_hold_the_axis() {
    let same = part(7);
    let runs: Vec<Vec<ImuSample>> = [7, 8, 9]
        .map(|seed| {
            simulated(&SimConfig {
                seed,
                ..same.clone()
            })
            .0
        })
        .into();
    let slices: Vec<&[ImuSample]> = runs.iter().map(Vec::as_slice).collect();
    let options = RecordingCalibOptions::default();
    let cal = calibrate_gyro_from_recordings(&slices, &options).expect("three recordings");
    let (axes, recordings_chi2_per_dof) = axes_and_chi2(&cal);
    println!("one part, three recordings: χ²/dof {recordings_chi2_per_dof:?}, {axes:?}");
    assert!(axes.iter().all(|a| a.fitted()), "{axes:?}");
    // Two degrees of freedom: χ²/dof above 4.6 has a 1 % chance per axis; the cross-axis terms
    // the mode leaves out bias every recording alike.
    assert!(
        recordings_chi2_per_dof.iter().all(|c| *c < 4.6),
        "{recordings_chi2_per_dof:?}"
    );
    let mut changed = SimConfig {
        seed: 10,
        ..same.clone()
    };
    changed.gyro_scale_error.z += 0.03;
    let other = simulated(&changed).0;
    let mut slices = slices;
    slices.push(&other);
    let held = calibrate_gyro_from_recordings(&slices, &options).expect("four recordings");
    let ImuCalibMethod::Recording { axes, .. } = held.method else {
        panic!("not the recording method");
    };
    assert!(
        matches!(axes[2], GyroAxisFit::Disagree { chi2_per_dof, dof: 3 } if chi2_per_dof > 20.0),
        "{:?}",
        axes[2]
    );
    assert!(
        axes[2]
            .to_string()
            .contains("the recordings disagree beyond their σ")
    );
    assert!((held.gyro_matrix[(2, 2)] - 1.0).abs() < f64::EPSILON);
    let options = RecordingCalibOptions {
        max_disagreement_z: f64::INFINITY,
        ..options
    };
    let cal = calibrate_gyro_from_recordings(&slices, &options).expect("four recordings");
    let (axes, recordings_chi2_per_dof) = axes_and_chi2(&cal);
    println!(
        "a changed part added: χ²/dof {recordings_chi2_per_dof:?}, {axes:?}, scale σ {:?}",
        cal.gyro_scale_sigma.as_slice()
    );
    assert!(
        recordings_chi2_per_dof[2] > 20.0,
        "{recordings_chi2_per_dof:?}"
    );
    let widened = cal.gyro_scale_sigma.z / cal.gyro_scale_sigma.y;
    assert!(
        widened > 0.5 * recordings_chi2_per_dof[2].sqrt(),
        "σ z / σ y = {widened}"
    );
    let strict = RecordingCalibOptions {
        max_scale_sigma: 0.5 * cal.gyro_scale_sigma.z,
        ..options
    };
    let cal = calibrate_gyro_from_recordings(&slices, &strict).expect("four recordings");
    let ImuCalibMethod::Recording { axes, .. } = cal.method else {
        panic!("not the recording method");
    };
    assert!(axes[0].fitted() && axes[1].fitted(), "{axes:?}");
    match axes[2] {
        GyroAxisFit::Uncertain { chi2_per_dof, .. } => assert!(chi2_per_dof > 20.0),
        other => panic!("z should be held, got {other:?}"),
    }
    assert!(axes[2].to_string().contains("the recordings disagree"));
    assert!((cal.gyro_matrix[(2, 2)] - 1.0).abs() < f64::EPSILON);
}

#[test]
fn no_window_is_integrated_across_a_gap_in_the_time_stamps() {
    // A 60 ms gap (6 samples dropped) every second: more than the 3 sample periods a window
    // may step over, so no 2 s window is usable and the calibration is refused; with one
    // sample dropped a second (a 20 ms step) every window may still be used.
    let (samples, config, bias) = recording_with_bias(1);
    let dropping = |n: usize| -> Vec<ImuSample> {
        samples
            .iter()
            .enumerate()
            .filter(|(i, _)| i % 100 >= n)
            .map(|(_, s)| *s)
            .collect()
    };
    let gaps = calibrate_gyro_from_recordings(&[&dropping(6)], &full());
    assert!(
        matches!(
            gaps,
            Err(RecordingCalibError::TooFewWindows { found: 0, .. })
        ),
        "{gaps:?}"
    );
    let cal = calibrate_gyro_from_recordings(&[&dropping(1)], &full()).expect("calibrates");
    let e = errors(&cal, &config, &bias);
    // Bounds as for the whole recording (measured there within 0.165 % and 0.052 °/s).
    assert!(e.scale.amax() < 0.003, "scale {:?}", e.scale);
    assert!(e.bias_deg_per_s < 0.2, "bias {}", e.bias_deg_per_s);
}

#[test]
fn the_methods_are_named_as_the_json_spells_them() {
    use imulab_core::calibration::imu::ImuCalibMethod;
    assert_eq!(ImuCalibMethod::Guided.name(), "guided");
    assert!(ImuCalibMethod::Guided.accel_estimated());
    let (samples, _) = recording(2);
    let cal = calibrate_gyro_from_recordings(&[&samples], &RecordingCalibOptions::default())
        .expect("calibrates");
    assert_eq!(cal.method.name(), "recording");
    assert!(!cal.method.accel_estimated());
}
