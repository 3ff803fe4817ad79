//! The filter family (tilt, gyro integration, eCompass, Mahony, Madgwick, ESKF) against the
//! simulator's truth: static tilt, known rotations, gyro bias, earth frames and axis remaps,
//! bad samples skipped and counted. Every run is at most 60 s of 100 Hz data.

use imulab_core::filter::{
    AxisRemap, ECompass, EarthFrame, Eskf, EskfParams, FILTERS, GyroIntegration, Madgwick,
    MadgwickParams, OrientationFilter, SensorRemap, Tilt, build_filter, run_filter,
    run_filter_remapped,
};
use imulab_core::formats::ImuSample;
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{MotionConfig, SimConfig, SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};

fn sim(config: &SimConfig) -> SimOutput {
    simulate(config).expect("valid simulator config")
}

/// Total angle between estimate and truth, degrees.
fn total_deg(est: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> f64 {
    est.angle_to(truth).to_degrees()
}

/// Tilt error, degrees: angle between estimated and true "down" in the body frame.
fn tilt_deg(est: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> f64 {
    let down = Vector3::z();
    (est.inverse() * down)
        .angle(&(truth.inverse() * down))
        .to_degrees()
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

fn max(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, f64::max)
}

/// A still body in `initial` orientation.
fn static_config(initial: UnitQuaternion<f64>) -> SimConfig {
    SimConfig {
        duration_secs: 10.0,
        initial_earth_from_body: initial,
        motion: MotionConfig {
            amplitude_rad_per_s: 0.0,
            ..MotionConfig::default()
        },
        ..SimConfig::default()
    }
}

fn tilted_orientations() -> Vec<UnitQuaternion<f64>> {
    vec![
        UnitQuaternion::identity(),
        quat_from_ypr(0.0, 0.4, -0.7),
        quat_from_ypr(1.2, -1.1, 2.5),
        quat_from_ypr(-2.0, 0.2, 3.0),
        // Upside down (z up): roll 180°.
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    ]
}

#[test]
fn static_tilt_every_filter_with_an_accelerometer() {
    for initial in tilted_orientations() {
        // Noise-free: tilt and eCompass are exact, the others hold the exact start.
        let out = sim(&static_config(initial).without_noise());
        for spec in FILTERS.iter().filter(|f| f.needs.accel) {
            let mut f = build_filter(spec.name, true).expect("builds");
            let est = run_filter(&mut *f, &out.samples);
            let err = max((0..est.len()).map(|k| tilt_deg(&est[k], &out.truth.earth_from_body[k])));
            // Madgwick's normalised gradient step has the fixed size β·dt even at the optimum
            // (0.041 rad/s · 0.01 s ≈ 0.023°): it chatters by that much.
            let bound = if spec.name == "madgwick" { 0.05 } else { 1e-6 };
            assert!(
                err < bound,
                "{}: noise-free static tilt error {err}°",
                spec.name
            );
        }
        // Noisy: the tilt is still right to well under a degree.
        let out = sim(&static_config(initial));
        for spec in FILTERS.iter().filter(|f| f.needs.accel) {
            let mut f = build_filter(spec.name, true).expect("builds");
            let est = run_filter(&mut *f, &out.samples);
            let err = rms((0..est.len()).map(|k| tilt_deg(&est[k], &out.truth.earth_from_body[k])));
            println!("{}: static noisy tilt RMS {err:.4}°", spec.name);
            let bound = match spec.name {
                // Single readings: 2e-3 m/s²/√Hz · √(100 Hz) / g ≈ 0.12° per axis, ≈ 0.17° tilt.
                "tilt" | "ecompass" => 0.25,
                _ => 0.1,
            };
            assert!(err < bound, "{}: static tilt RMS {err}°", spec.name);
        }
    }
}

#[test]
fn ecompass_is_exact_on_a_rotating_body_and_reports_the_inclination() {
    // The simulated body only rotates (no linear acceleration): the eCompass is exact.
    let config = SimConfig {
        initial_earth_from_body: quat_from_ypr(0.5, -0.3, 1.0),
        ..SimConfig::ideal()
    };
    let out = sim(&config);
    let mut f = ECompass::default();
    let est = run_filter(&mut f, &out.samples);
    let err = max((0..est.len()).map(|k| total_deg(&est[k], &out.truth.earth_from_body[k])));
    assert!(err < 1e-6, "eCompass error {err}°");
    let delta = f.inclination_rad().expect("inclination");
    assert!(
        (delta - config.field_inclination_rad).abs() < 1e-9,
        "δ = {}°",
        delta.to_degrees()
    );
    let scalars = f.internals().scalars;
    let reported = scalars
        .iter()
        .find(|(n, _)| *n == "inclination_rad")
        .expect("δ in internals")
        .1;
    assert!((reported - delta).abs() < 1e-15);
    // Noisy: each reading's error stays small, the inclination is right to a fraction of a
    // degree.
    let out = sim(&SimConfig {
        initial_earth_from_body: quat_from_ypr(0.5, -0.3, 1.0),
        ..SimConfig::default()
    });
    let mut f = ECompass::default();
    let est = run_filter(&mut f, &out.samples);
    let err = rms((0..est.len()).map(|k| total_deg(&est[k], &out.truth.earth_from_body[k])));
    println!("eCompass noisy total RMS {err:.3}°");
    // Mostly heading: 0.2 µT noise on a 19 µT horizontal field is ≈ 0.6°.
    assert!(err < 1.0, "eCompass noisy RMS {err}°");
    let delta = f.inclination_rad().expect("inclination").to_degrees();
    assert!((delta - 67.0).abs() < 1.0, "δ = {delta}°");
}

#[test]
fn tilt_follows_a_rotating_body_exactly_in_roll_and_pitch() {
    let out = sim(&SimConfig::ideal());
    let mut f = Tilt::default();
    let est = run_filter(&mut f, &out.samples);
    let err = max((0..est.len()).map(|k| tilt_deg(&est[k], &out.truth.earth_from_body[k])));
    assert!(err < 1e-5, "tilt error {err}°");
    // Heading is always 0: the estimate's x axis has no east component.
    for q in &est {
        assert!((q * Vector3::x()).y.abs() < 1e-9);
    }
}

#[test]
fn gyro_integration_reproduces_a_known_rotation_and_drifts_with_the_bias() {
    let config = SimConfig {
        initial_earth_from_body: quat_from_ypr(-1.0, 0.3, 0.2),
        ..SimConfig::ideal()
    };
    let out = sim(&config);
    let mut f = GyroIntegration::default();
    let est = run_filter(&mut f, &out.samples);
    let err = max((0..est.len()).map(|k| total_deg(&est[k], &out.truth.earth_from_body[k])));
    println!("gyro-only on the ideal recording: max error {err:.2e}°");
    assert!(err < 1e-7, "gyro-only error {err}°");

    // Still body, constant bias b: after T seconds the error is exactly |b|·T.
    let bias = Vector3::new(0.01, -0.02, 0.015);
    let out = sim(&SimConfig {
        gyro_bias_rad_per_s: bias,
        ..static_config(quat_from_ypr(0.3, 0.1, -0.2)).without_noise()
    });
    let mut f = GyroIntegration::default();
    let est = run_filter(&mut f, &out.samples);
    let last = est.len() - 1;
    let t = out.samples[last].time_secs - out.samples[0].time_secs;
    let err = est[last].angle_to(&out.truth.earth_from_body[last]);
    assert!(
        (err - bias.norm() * t).abs() < 1e-9,
        "drift {err} rad, expected {}",
        bias.norm() * t
    );
}

const BIAS: Vector3<f64> = Vector3::new(0.01, -0.02, 0.015); // rad/s: 0.57, −1.15, 0.86 °/s

fn moving_config(seed: u64, bias: Vector3<f64>) -> SimConfig {
    SimConfig {
        seed,
        gyro_bias_rad_per_s: bias,
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        ..SimConfig::default()
    }
}

#[test]
fn madgwick_tracks_a_moving_body_6d_and_9d() {
    for seed in [1u64, 2] {
        let out = sim(&moving_config(seed, Vector3::zeros()));
        let truth = &out.truth.earth_from_body;
        let mut f = Madgwick::default();
        let est = run_filter(&mut f, &out.samples);
        let total = rms((0..est.len()).map(|k| total_deg(&est[k], &truth[k])));
        let mut f6 = Madgwick::new(MadgwickParams {
            use_mag: false,
            ..MadgwickParams::default()
        })
        .expect("valid");
        let est6 = run_filter(&mut f6, &out.samples);
        let tilt6 = rms((0..est6.len()).map(|k| tilt_deg(&est6[k], &truth[k])));
        println!("Madgwick seed {seed}: 9D total RMS {total:.3}°, 6D tilt RMS {tilt6:.3}°");
        // A fixed-rate correction (β = 0.041 rad/s) lags the motion: tenths of a degree.
        assert!(total < 0.8, "9D RMS {total}°");
        assert!(tilt6 < 0.6, "6D tilt RMS {tilt6}°");
    }
}

#[test]
fn eskf_learns_the_gyro_bias_6d_and_9d() {
    for seed in [1u64, 2] {
        let out = sim(&moving_config(seed, BIAS));
        let truth = &out.truth.earth_from_body;
        let last_20_s = out.samples.len() - 2000..out.samples.len();
        for use_mag in [true, false] {
            let mut f = Eskf::new(EskfParams {
                use_mag,
                ..EskfParams::default()
            })
            .expect("valid");
            let est = run_filter(&mut f, &out.samples);
            let bias_err = (f.gyro_bias_estimate_rad_per_s() - BIAS)
                .norm()
                .to_degrees();
            let tilt = rms(last_20_s.clone().map(|k| tilt_deg(&est[k], &truth[k])));
            let total = rms(last_20_s.clone().map(|k| total_deg(&est[k], &truth[k])));
            println!(
                "ESKF seed {seed} mag {use_mag}: last 20 s tilt RMS {tilt:.3}°, total RMS \
                 {total:.3}°, bias error {bias_err:.4} °/s"
            );
            assert!(tilt < 0.2, "tilt RMS {tilt}°");
            if use_mag {
                assert!(total < 0.3, "9D total RMS {total}°");
                // 5 % of the 1.5 °/s bias after 60 s (the defaults trust the accelerometer little).
                assert!(bias_err < 0.08, "9D bias error {bias_err} °/s");
            } else {
                // The bias about the (moving) vertical is observable only through the motion.
                assert!(bias_err < 0.15, "6D bias error {bias_err} °/s");
            }
            let internals = f.internals();
            assert_eq!(
                internals.gyro_bias_rad_per_s,
                Some(f.gyro_bias_estimate_rad_per_s())
            );
        }
        // Without bias states (gyro-only) the same recording drifts by degrees.
        let est = run_filter(&mut GyroIntegration::default(), &out.samples);
        let drift = rms(last_20_s.clone().map(|k| total_deg(&est[k], &truth[k])));
        println!("gyro-only seed {seed}: last 20 s total RMS {drift:.2}°");
        assert!(drift > 2.0, "gyro-only drift {drift}°");
    }
}

#[test]
fn output_frames_round_trip_and_match_from_ned() {
    let out = sim(&SimConfig {
        duration_secs: 10.0,
        ..moving_config(3, BIAS)
    });
    for spec in FILTERS {
        let mut f = build_filter(spec.name, true).expect("builds");
        let ned = run_filter(&mut *f, &out.samples);
        for frame in EarthFrame::ALL {
            f.reset();
            let q = run_filter_remapped(&mut *f, &out.samples, &SensorRemap::IDENTITY, frame);
            for k in (0..q.len()).step_by(37) {
                assert!(q[k].angle_to(&frame.from_ned(ned[k])) < 1e-12);
                assert!(frame.to_ned(q[k]).angle_to(&ned[k]) < 1e-12);
            }
            // ENU: the body's x axis pointing north is (0, 1, 0); NWU: (1, 0, 0).
            if frame == EarthFrame::Enu {
                let north_ned = ned[0] * Vector3::x();
                let north_enu = q[0] * Vector3::x();
                assert!(
                    (north_enu - Vector3::new(north_ned.y, north_ned.x, -north_ned.z)).norm()
                        < 1e-12
                );
            }
        }
    }
}

/// The samples as a sensor mounted with `body_from_sensor` reads them.
fn to_sensor_axes(samples: &[ImuSample], remap: &SensorRemap) -> Vec<ImuSample> {
    let inverse = SensorRemap {
        gyro: remap.gyro.inverse(),
        accel: remap.accel.inverse(),
        mag: remap.mag.inverse(),
    };
    samples.iter().map(|s| inverse.apply(s)).collect()
}

#[test]
fn every_axis_remap_round_trips_through_every_filter() {
    let out = sim(&SimConfig {
        duration_secs: 5.0,
        ..moving_config(5, BIAS)
    });
    for spec in FILTERS {
        let mut f = build_filter(spec.name, true).expect("builds");
        let reference = run_filter(&mut *f, &out.samples);
        for remap in AxisRemap::all() {
            let sensor_remap = SensorRemap::all_sensors(remap);
            let sensor_samples = to_sensor_axes(&out.samples, &sensor_remap);
            f.reset();
            let est = run_filter_remapped(&mut *f, &sensor_samples, &sensor_remap, EarthFrame::Ned);
            let err = max((0..est.len()).map(|k| est[k].angle_to(&reference[k])));
            assert!(err < 1e-9, "{} {remap}: {err} rad", spec.name);
        }
    }
}

#[test]
fn a_magnetometer_with_other_axes_needs_its_own_remap() {
    // An MPU-9250-like board: the magnetometer's axes are (+y, +x, −z) of the body's.
    let mag_remap = AxisRemap::parse("+y+x-z").expect("valid");
    let remap = SensorRemap {
        mag: mag_remap,
        ..SensorRemap::IDENTITY
    };
    let out = sim(&SimConfig {
        duration_secs: 20.0,
        ..moving_config(6, Vector3::zeros())
    });
    let truth = &out.truth.earth_from_body;
    let board = to_sensor_axes(&out.samples, &remap);
    for name in ["ecompass", "mahony", "madgwick", "eskf"] {
        let mut f = build_filter(name, true).expect("builds");
        let right = run_filter_remapped(&mut *f, &board, &remap, EarthFrame::Ned);
        f.reset();
        let wrong = run_filter(&mut *f, &board);
        let last_5_s = right.len() - 500..right.len();
        let right_err = rms(last_5_s.clone().map(|k| total_deg(&right[k], &truth[k])));
        let wrong_err = rms(last_5_s.map(|k| total_deg(&wrong[k], &truth[k])));
        println!("{name}: mag remapped {right_err:.3}°, not remapped {wrong_err:.1}°");
        assert!(right_err < 1.0, "{name}: {right_err}°");
        assert!(wrong_err > 10.0, "{name}: {wrong_err}°");
    }
}

#[test]
fn non_finite_samples_are_skipped_counted_and_never_propagated() {
    let out = sim(&SimConfig {
        duration_secs: 30.0,
        ..moving_config(7, BIAS)
    });
    let clean = out.samples.clone();
    let mut samples = out.samples.clone();
    let (mut n_gyro, mut n_accel, mut n_mag) = (0u64, 0u64, 0u64);
    let mut bad = Vec::new();
    for (k, s) in samples.iter_mut().enumerate().skip(1) {
        if [50, 30, 10].contains(&(k % 97)) || k % 89 == 30 || k % 83 == 10 {
            bad.push(k);
        }
        if k % 97 == 50 {
            s.gyro_rad_per_s = Some(Vector3::new(f64::NAN, 0.0, 0.0));
            n_gyro += 1;
        } else if k % 89 == 30 {
            s.accel_m_per_s2 = Some(Vector3::new(0.0, f64::INFINITY, 0.0));
            n_accel += 1;
        } else if k % 83 == 10 {
            s.mag_ut = Some(Vector3::new(0.0, 0.0, f64::NAN));
            n_mag += 1;
        }
    }
    let mut diffs: Vec<(&str, f64)> = Vec::new();
    for spec in FILTERS {
        let mut f = build_filter(spec.name, true).expect("builds");
        let est = run_filter(&mut *f, &samples);
        assert!(
            est.iter()
                .all(|q| q.coords.iter().all(|x| x.is_finite()) && (q.norm() - 1.0).abs() < 1e-9),
            "{}: non-finite or non-unit output",
            spec.name
        );
        let stats = f.stats();
        let reads_gyro = spec.needs.gyro;
        let reads_accel_always = spec.needs.accel;
        let reads_mag_always =
            spec.needs.mag_required || (spec.needs.mag_optional && spec.needs.accel);
        assert_eq!(
            stats.skipped_non_finite,
            if reads_gyro { n_gyro } else { 0 },
            "{}: {stats:?}",
            spec.name
        );
        assert_eq!(
            stats.rejected_accel,
            if reads_accel_always { n_accel } else { 0 },
            "{}: {stats:?}",
            spec.name
        );
        assert_eq!(
            stats.rejected_mag,
            if reads_mag_always { n_mag } else { 0 },
            "{}: {stats:?}",
            spec.name
        );
        // Away from the bad samples (where the last estimate is held) the estimate stays
        // close to the clean run's: a skipped gyro sample's interval is integrated with the
        // next sample's rate, a missing reading only delays a correction.
        f.reset();
        let reference = run_filter(&mut *f, &clean);
        let diff = max((0..est.len())
            .filter(|k| !bad.contains(k))
            .map(|k| total_deg(&est[k], &reference[k])));
        println!(
            "{}: max difference to the clean run {diff:.3}°, {stats:?}",
            spec.name
        );
        diffs.push((spec.name, diff));
    }
    for (name, diff) in diffs {
        assert!(diff < 0.3, "{name}: {diff}°");
    }
}

#[test]
fn gaps_and_bad_timestamps_are_skipped_not_fatal() {
    let out = sim(&SimConfig {
        duration_secs: 20.0,
        timestamp_jitter_secs: 0.003,
        ..moving_config(8, Vector3::zeros())
    });
    let mut samples = out.samples.clone();
    // A NaN timestamp, a repeated one, and a 2 s dropout (longer than max_dt_secs = 1 s).
    samples[300].time_secs = f64::NAN;
    samples[600].time_secs = samples[599].time_secs;
    samples.drain(1000..1200);
    for spec in FILTERS {
        let mut f = build_filter(spec.name, true).expect("builds");
        let est = run_filter(&mut *f, &samples);
        assert!(
            est.iter().all(|q| q.coords.iter().all(|x| x.is_finite())),
            "{}",
            spec.name
        );
        if spec.needs.gyro {
            assert!(
                f.stats().skipped_bad_dt >= 3,
                "{}: {:?}",
                spec.name,
                f.stats()
            );
        }
    }
}

#[test]
fn parameters_are_documented_and_checked() {
    for spec in FILTERS {
        let mut f = build_filter(spec.name, true).expect("builds");
        let params = f.parameters();
        assert!(!params.is_empty(), "{}", spec.name);
        for p in &params {
            assert!(
                !p.doc.is_empty() && p.min <= p.default && p.default <= p.max,
                "{p:?}"
            );
            assert!(
                p.name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c == '_' || c.is_ascii_digit())
            );
            let other = if p.value < p.max { p.max } else { p.min };
            f.set_parameter(p.name, other).expect("in range");
            let now = f
                .parameters()
                .into_iter()
                .find(|q| q.name == p.name)
                .expect("listed");
            assert!((now.value - other).abs() < 1e-12, "{}: {p:?}", spec.name);
            f.set_parameter(p.name, p.value).expect("back");
            assert!(f.set_parameter(p.name, f64::NAN).is_err());
            assert!(f.set_parameter(p.name, p.max + 1.0).is_err());
        }
        assert!(f.set_parameter("no_such_parameter", 1.0).is_err());
        assert_eq!(
            f.parameters(),
            params,
            "{}: unchanged after errors",
            spec.name
        );
    }
}

/// Heading error (earth frame, radians) of `est` against `truth`: the angle about the vertical
/// of `est ⊗ truth⁻¹`.
fn heading_error_rad(est: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> f64 {
    let e = est * truth.inverse();
    2.0 * e.k.atan2(e.w)
}

/// 6D ESKF on a body that barely turns while it is shaken back and forth (BROAD's slow
/// translation trials): nothing observes the heading, but it must only drift as the gyro's
/// noise and the unknown vertical bias make it, not walk away. The drift is the largest
/// change of the heading error after the first 2 s (6D has an arbitrary constant offset).
fn eskf_6d_heading_drift_deg(max_heading_sigma_rad: f64, seed: u64, bias: Vector3<f64>) -> f64 {
    use imulab_core::sim::LinearAccelEpisode;
    let out = sim(&SimConfig {
        duration_secs: 60.0,
        seed,
        gyro_bias_rad_per_s: bias,
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        motion: MotionConfig {
            amplitude_rad_per_s: 0.05,
            ..MotionConfig::default()
        },
        linear_accel_episodes: (0..5)
            .map(|k| LinearAccelEpisode {
                start_secs: 5.0 + 11.0 * f64::from(k),
                duration_secs: 8.0,
                amplitude_m_per_s2: 2.0,
                frequency_hz: 0.5,
                direction_ned: Vector3::new(1.0, 0.5 * f64::from(k % 2), 0.2),
            })
            .collect(),
        ..SimConfig::default()
    });
    let mut f = Eskf::new(EskfParams {
        use_mag: false,
        max_heading_sigma_rad,
        ..EskfParams::default()
    })
    .expect("valid");
    let est = run_filter(&mut f, &out.samples);
    let truth = &out.truth.earth_from_body;
    let start = heading_error_rad(&est[200], &truth[200]);
    let drift = (200..est.len())
        .map(|k| {
            let d = heading_error_rad(&est[k], &truth[k]) - start;
            // Wrap to (−π, π].
            d.sin().atan2(d.cos()).abs()
        })
        .fold(0.0, f64::max);
    drift.to_degrees()
}

#[test]
fn eskf_6d_heading_does_not_walk_away_while_translating() {
    for seed in [1u64, 2] {
        // A small bias (0.11, −0.06 °/s, BROAD's order), none of it about the vertical: with
        // the unknown vertical bias of `moving_config` the drift would be the physics' (nothing
        // observes it while the body barely turns).
        let bias = Vector3::new(0.002, -0.001, 0.0);
        let capped =
            eskf_6d_heading_drift_deg(EskfParams::default().max_heading_sigma_rad, seed, bias);
        let uncapped = eskf_6d_heading_drift_deg(10.0, seed, bias);
        println!(
            "ESKF 6D seed {seed}: heading drift over 58 s {capped:.2}° (heading covariance not \
             capped: {uncapped:.2}°)"
        );
        // Measured: 0.72° and 1.10° (with the cap off: 4.0° and 7.7°).
        assert!(capped < 2.0, "6D heading drift {capped}°");
        // The scenario exercises the leak: without the cap the heading walks away.
        assert!(uncapped > 3.0, "uncapped drift {uncapped}°");
    }
}

#[test]
fn every_sample_of_a_clean_recording_is_counted_as_used() {
    // `FilterStats::updates` counts the samples used, the first (initialising) one included: on
    // a recording without gaps or bad readings that is every sample.
    let out = sim(&SimConfig {
        duration_secs: 5.0,
        ..moving_config(9, BIAS)
    });
    for spec in FILTERS {
        let mut f = build_filter(spec.name, true).expect("builds");
        run_filter(&mut *f, &out.samples);
        let stats = f.stats();
        assert_eq!(
            stats.updates,
            out.samples.len() as u64,
            "{}: {stats:?}",
            spec.name
        );
    }
}

#[test]
fn imulab_learns_the_fields_dip_at_every_heading() {
    // A still, level body in a 50 µT field dipping 60°, facing north, east, south or west: the
    // dip imulab learns as its reference is the field's, whatever the heading, and no reading
    // is judged disturbed.
    let dip = 60_f64.to_radians();
    for heading_deg in [0.0, 90.0, 180.0, 270.0] {
        let yaw = f64::to_radians(heading_deg);
        let samples: Vec<ImuSample> = (0..1000)
            .map(|k| {
                // Body frame of a level body at heading `yaw`: Rz(yaw)ᵀ·(B·cos dip, 0, B·sin dip)
                // (NED), with a 0.01 µT alternation so that no reading repeats the last.
                let wobble = if k % 2 == 0 { 0.01 } else { -0.01 };
                let mag = Vector3::new(yaw.cos(), -yaw.sin(), 0.0) * (50.0 * dip.cos())
                    + Vector3::new(wobble, 0.0, 50.0 * dip.sin());
                ImuSample {
                    time_secs: f64::from(k) * 0.01,
                    gyro_rad_per_s: Some(Vector3::zeros()),
                    accel_m_per_s2: Some(Vector3::new(0.0, 0.0, -9.806_65)),
                    mag_ut: Some(mag),
                }
            })
            .collect();
        let mut f = build_filter("imulab", true).expect("builds");
        run_filter(&mut *f, &samples);
        let internals = f.internals();
        let learnt = internals
            .scalars
            .iter()
            .find(|(name, _)| *name == "mag_ref_dip_rad")
            .map(|(_, v)| v.to_degrees())
            .expect("imulab reports its reference dip");
        println!("heading {heading_deg}°: reference dip {learnt:.4}°");
        assert!(
            (learnt - 60.0).abs() < 0.05,
            "heading {heading_deg}°: dip {learnt}°"
        );
        assert_eq!(
            internals.mag_disturbed,
            Some(false),
            "heading {heading_deg}°"
        );
    }
}

#[test]
fn eskf_gate_scales_an_outliers_step_by_gamma_over_its_distance() {
    // The Huber gate as documented: an innovation `m` standard deviations away (m > γ) moves
    // the state `γ/m` as far as the plain Kalman update would. Two filters, gated (the default
    // γ = 3) and not (γ = 0), with a magnetometer trusted ten times more than by default (so
    // that a wrong reading is many σ away), see 5 s of an exact still, level body facing north
    // in a field dipping 60°, then one magnetometer reading turned 60° in heading.
    let g = imulab_core::STANDARD_GRAVITY_M_PER_S2;
    let accel = Vector3::new(0.0, 0.0, -g);
    let dip = 60_f64.to_radians();
    let field = |heading: f64| {
        // The body faces north; a field turned by `heading` about down, in the body frame.
        Vector3::new(
            50.0 * dip.cos() * heading.cos(),
            -50.0 * dip.cos() * heading.sin(),
            50.0 * dip.sin(),
        )
    };
    let trusted = EskfParams {
        mag_noise_rad_sqrt_s: 0.005,
        ..EskfParams::default()
    };
    let mut gated = Eskf::new(trusted).expect("valid");
    let mut plain = Eskf::new(EskfParams {
        gate_sigmas: 0.0,
        ..trusted
    })
    .expect("valid");
    for _ in 0..500 {
        for f in [&mut gated, &mut plain] {
            f.update(0.01, Vector3::zeros(), Some(accel), Some(field(0.0)));
        }
    }
    assert_eq!(
        gated.state(),
        plain.state(),
        "no innovation reached the gate"
    );
    let before = gated.earth_from_body();
    for f in [&mut gated, &mut plain] {
        f.update(
            0.01,
            Vector3::zeros(),
            Some(accel),
            Some(field(60_f64.to_radians())),
        );
    }
    let m = gated.state().last_innovation_sigmas;
    println!("the turned reading is {m:.2} σ away");
    assert!(m > 10.0, "the turned reading is {m} σ away");
    let step_gated = gated.earth_from_body().angle_to(&before);
    let step_plain = plain.earth_from_body().angle_to(&before);
    assert!(step_plain > 0.0);
    let ratio = step_gated / step_plain;
    assert!(
        (ratio - 3.0 / m).abs() < 1e-6 * (3.0 / m),
        "gated step {step_gated} rad, plain {step_plain} rad: ratio {ratio}, γ/m {}",
        3.0 / m
    );
}
