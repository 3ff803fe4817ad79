//! The multi-position IMU calibration (`calibration::imu`) on simulated guided sessions whose
//! sensor errors are drawn from a consumer part's datasheet (MPU-6050: gyro and accelerometer
//! scale ±3 %, cross-axis ±2 %, gyro bias 0.8 °/s, accelerometer bias 2.8 mg, its noise
//! densities), against the simulator's truth.
//!
//! Each test prints what it measures per PRNG seed:
//! `cargo test --release -p imulab_core --test calibration_imu -- --nocapture`. The figures
//! quoted over seeds 101–124 (more sessions than the tests run) come from
//! `cargo run --release -p imulab_core --example imu_cal_plan -- --seeds 101-124 --per-seed`.

use imulab_core::calibration::imu::{
    ImuCalibError, ImuCalibOptions, ImuCalibration, calibrate_imu,
};
use imulab_core::formats::ImuSample;
use imulab_core::sim::grades::grade;
use imulab_core::sim::{GuidedSession, SimConfig, SimOutput, simulate};
use nalgebra::Vector3;

#[path = "imu_cal_truth/mod.rs"]
mod truth;

#[path = "imu_turn_sessions/mod.rs"]
mod sessions;

/// A guided session: `rest_secs` still at the start, then `poses` × (a hand turn of 2.5 s, a
/// still attitude of 4.5 s), 100 Hz.
fn session(seed: u64, poses: usize, rest_secs: f64) -> (SimOutput, SimConfig) {
    let guided = GuidedSession {
        poses,
        initial_rest_secs: rest_secs,
        ..GuidedSession::default()
    };
    let base = guided.config(SimConfig {
        seed,
        ..SimConfig::default()
    });
    let config = grade("mpu6050").expect("a known grade").apply(base);
    (simulate(&config).expect("valid config"), config)
}

/// `cal` against the simulator's truth. The bias wanders (the part's bias instability): its
/// truth is its mean over the still samples, which is what a constant bias can be.
fn errors_against_truth(
    cal: &ImuCalibration,
    out: &SimOutput,
    config: &SimConfig,
) -> truth::CalErrors {
    let still: Vec<usize> = cal
        .still_intervals
        .iter()
        .flat_map(|iv| iv.start..iv.end)
        .collect();
    let true_bias = still
        .iter()
        .map(|&k| out.truth.gyro_bias_series_rad_per_s[k])
        .sum::<Vector3<f64>>()
        / still.len() as f64;
    truth::errors(&cal.correction(), config, &true_bias)
}

#[test]
fn a_two_minute_guided_session_recovers_a_consumer_imus_errors() {
    // The estimator's design (the gyro's part in finding still intervals, the joint fit with
    // each attitude's gravity direction as an unknown, the bias interpolated between the
    // still means) was chosen on PRNG seeds 1–16; these seeds took no part in it.
    let seeds = 101..=108;
    let mut gyro_scale_errs = Vec::new();
    for seed in seeds {
        // 3 s at rest, 16 attitudes: 115 s.
        let (out, config) = session(seed, 16, 3.0);
        let cal = calibrate_imu(&out.samples, &ImuCalibOptions::default())
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let e = errors_against_truth(&cal, &out, &config);
        let (bias_err_mg, scale_err, gyro_scale_err, misalign_err_deg, gyro_bias_err) = (
            e.accel_bias_mg,
            e.accel_scale,
            e.gyro_scale,
            e.misalignment_deg,
            e.gyro_bias_deg_per_s,
        );
        println!(
            "seed {seed}: {} attitudes; accel bias {bias_err_mg:.3} mg, scale {:.4} %; gyro \
             scale {:.4} % (σ {:.4} %), misalignment {misalign_err_deg:.4}°, bias \
             {gyro_bias_err:.4} °/s; turned {:.0}/{:.0}/{:.0}°",
            cal.still_intervals.len(),
            scale_err * 100.0,
            gyro_scale_err * 100.0,
            cal.gyro_scale_sigma.amax() * 100.0,
            cal.turned_rad.x.to_degrees(),
            cal.turned_rad.y.to_degrees(),
            cal.turned_rad.z.to_degrees(),
        );
        assert_eq!(
            cal.still_intervals.len(),
            17,
            "seed {seed}: still attitudes"
        );
        // Measured over seeds 101–108 (printed above): accel scale at most 0.053 %, gyro scale
        // at most 0.064 % (the targets are 0.05 % each; over seeds 101–124 at most 0.068 % and
        // 0.070 %, on the sessions whose poses observe them worst, 101 and 109, where the fit's
        // own largest σ is 0.05–0.06 %). The remaining error is the still means' and the turns'
        // white noise as the fit's σ describes it (RMS error over seeds 101–124 and the three
        // axes: accel 0.020 % against an RMS σ of 0.019 %, gyro 0.022 % against 0.021 %). The
        // figures over seeds 101–124: the example named in this file's docs.
        assert!(
            bias_err_mg < 1.0,
            "seed {seed}: accel bias {bias_err_mg} mg"
        );
        assert!(scale_err < 6e-4, "seed {seed}: accel scale {scale_err}");
        assert!(
            gyro_bias_err < 0.005,
            "seed {seed}: gyro bias {gyro_bias_err} °/s"
        );
        assert!(
            gyro_scale_err < 7e-4,
            "seed {seed}: gyro scale {gyro_scale_err}"
        );
        assert!(misalign_err_deg < 0.05, "seed {seed}: {misalign_err_deg}°");
        gyro_scale_errs.push(gyro_scale_err);
    }
    // The typical session meets the gyro scale target: the median over seeds 101–108, measured
    // 0.028 %.
    gyro_scale_errs.sort_by(f64::total_cmp);
    let median = 0.5 * (gyro_scale_errs[3] + gyro_scale_errs[4]);
    println!("median gyro scale error {:.3} %", median * 100.0);
    assert!(median < 4e-4, "median gyro scale error {median}");
}

#[test]
fn a_two_minute_planned_session_meets_the_targets() {
    // The session the app asks for: the pose plan (each face up, then the diagonals), each
    // reached by the smallest turn and missed as a hand misses it, held 8 s: 118.5 s. The
    // hold was chosen on PRNG seeds 1–16; these seeds took no part in it.
    let guided = GuidedSession::planned();
    assert!(guided.duration_secs() <= 120.0);
    for seed in 101..=108 {
        let base = guided.config(SimConfig {
            seed,
            ..SimConfig::default()
        });
        let config = grade("mpu6050").expect("a known grade").apply(base);
        let out = guided.simulate(&config).expect("valid config");
        let cal = calibrate_imu(&out.samples, &ImuCalibOptions::default())
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert_eq!(
            cal.still_intervals.len(),
            12,
            "seed {seed}: still attitudes"
        );
        let e = errors_against_truth(&cal, &out, &config);
        println!(
            "seed {seed}: accel bias {:.3} mg, scale {:.4} %; gyro scale {:.4} % (σ {:.4} %), \
             misalignment {:.4}°, bias {:.4} °/s",
            e.accel_bias_mg,
            e.accel_scale * 100.0,
            e.gyro_scale * 100.0,
            cal.gyro_scale_sigma.amax() * 100.0,
            e.misalignment_deg,
            e.gyro_bias_deg_per_s,
        );
        // The targets. Measured over seeds 101–124 (the example named in this file's docs):
        // accel bias at most 0.22 mg, scale 0.024 %; gyro scale 0.043 %, misalignment 0.040°,
        // bias 0.0014 °/s.
        assert!(e.accel_bias_mg < 1.0, "seed {seed}: {e:?}");
        assert!(e.accel_scale < 5e-4, "seed {seed}: {e:?}");
        assert!(e.gyro_scale < 5e-4, "seed {seed}: {e:?}");
        assert!(e.misalignment_deg < 0.05, "seed {seed}: {e:?}");
        assert!(e.gyro_bias_deg_per_s < 0.01, "seed {seed}: {e:?}");
    }
}

#[test]
fn the_planned_session_is_determined_far_within_the_bound_and_meets_the_targets() {
    // The fit refuses a session that leaves a parameter it writes less sure than max_sigma
    // (1 %); the session the app asks for must never be refused for it, on the seeds the plan
    // was chosen on and on the held-out ones, and what it returns is what it returned before
    // the check (the check refuses, it changes no value): every target met.
    let options = ImuCalibOptions::default();
    let guided = GuidedSession::planned();
    let mut most: f64 = 0.0;
    for seed in (1..=16).chain(101..=124) {
        let base = guided.config(SimConfig {
            seed,
            ..SimConfig::default()
        });
        let config = grade("mpu6050").expect("a known grade").apply(base);
        let out = guided.simulate(&config).expect("valid config");
        let cal =
            calibrate_imu(&out.samples, &options).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        let sigma = cal.largest_sigma(options.gravity_m_per_s2);
        most = most.max(sigma);
        let e = errors_against_truth(&cal, &out, &config);
        assert!(e.accel_bias_mg < 1.0, "seed {seed}: {e:?}");
        assert!(e.accel_scale < 5e-4, "seed {seed}: {e:?}");
        assert!(e.gyro_scale < 5e-4, "seed {seed}: {e:?}");
        assert!(e.misalignment_deg < 0.05, "seed {seed}: {e:?}");
        assert!(e.gyro_bias_deg_per_s < 0.01, "seed {seed}: {e:?}");
    }
    println!(
        "planned sessions, seeds 1–16 and 101–124: largest σ {:.3} % of a reading",
        most * 100.0
    );
    // Measured: 0.038 % (the example in this file's docs prints it per layout), 26 times
    // below the bound; a tenfold margin is asserted.
    assert!(most < options.max_sigma / 10.0, "{most}");
}

#[test]
fn calibrated_readings_have_gravitys_norm_at_rest() {
    let (out, config) = session(4, 12, 3.0);
    let cal = calibrate_imu(&out.samples, &ImuCalibOptions::default()).expect("calibrates");
    let g = config.gravity_m_per_s2;
    // Over each still interval (a single reading's noise is about 4 mg at this density, a
    // still mean's about 0.2 mg), within four standard deviations of the mean's noise: the fit
    // estimates each attitude's gravity direction with the parameters, so it does not bend
    // the nine parameters to make thirteen noisy norms exact. Every attitude whose raw norm is
    // off by more than the bound is brought within it; one the raw sensor happens to read
    // within the noise of g is only kept within the bound.
    let (mut off, mut brought) = (0, 0);
    let (mut off_lo, mut off_hi) = (f64::INFINITY, 0.0_f64);
    for iv in &cal.still_intervals {
        let part = &out.samples[iv.start..iv.end];
        let bound = 4.0
            * config.accel_noise_density_m_per_s2_sqrt_hz
            * (config.rate_hz / part.len() as f64).sqrt()
            / g;
        let mean = |f: &dyn Fn(&ImuSample) -> Vector3<f64>| {
            part.iter().map(f).sum::<Vector3<f64>>() / part.len() as f64
        };
        let cal_norm = mean(&|s| cal.apply(s).accel_m_per_s2.expect("accel")).norm();
        let raw_norm = mean(&|s| s.accel_m_per_s2.expect("accel")).norm();
        assert!(
            (cal_norm / g - 1.0).abs() < bound,
            "{cal_norm} (bound {bound})"
        );
        if (raw_norm / g - 1.0).abs() > bound {
            off += 1;
            off_lo = off_lo.min((raw_norm / g - 1.0).abs());
            off_hi = off_hi.max((raw_norm / g - 1.0).abs());
            if (raw_norm / g - 1.0).abs() > (cal_norm / g - 1.0).abs() {
                brought += 1;
            }
        }
    }
    println!(
        "{off} of the {} attitudes off raw by {:.1}–{:.1} %",
        cal.still_intervals.len(),
        off_lo * 100.0,
        off_hi * 100.0
    );
    // Measured: 11 of the 13 attitudes are off raw by 0.4–2.2 %.
    assert!(off >= 10, "{off} attitudes off raw");
    assert_eq!(brought, off);
    assert!(cal.accel_rms_residual < 1e-3, "{}", cal.accel_rms_residual);
}

#[test]
fn too_few_attitudes_and_no_initial_rest_are_refused_with_the_reason() {
    let (out, _) = session(5, 6, 3.0);
    match calibrate_imu(&out.samples, &ImuCalibOptions::default()) {
        Err(ImuCalibError::TooFewPoses { found, needed }) => {
            assert_eq!((found, needed), (7, 9));
        }
        other => panic!("expected TooFewPoses, got {other:?}"),
    }
    // Starting in motion: the threshold cannot be learnt.
    let (out, _) = session(6, 12, 3.0);
    let moving: Vec<ImuSample> = out.samples[300..].to_vec();
    assert!(matches!(
        calibrate_imu(&moving, &ImuCalibOptions::default()),
        Err(ImuCalibError::TooFewPoses { .. } | ImuCalibError::NoInitialRest { .. })
    ));
    let no_gyro: Vec<ImuSample> = out
        .samples
        .iter()
        .map(|s| ImuSample {
            gyro_rad_per_s: None,
            ..*s
        })
        .collect();
    assert!(matches!(
        calibrate_imu(&no_gyro, &ImuCalibOptions::default()),
        Err(ImuCalibError::MissingSensor { .. })
    ));
    assert!(calibrate_imu(&[], &ImuCalibOptions::default()).is_err());
}

#[test]
fn a_session_on_the_six_faces_alone_is_refused_for_the_accelerometers_angles() {
    use sessions::Step;
    let options = ImuCalibOptions::default();
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    // From flat, a quarter turn about x, z and y in turn, four times: gravity along each body
    // axis both ways, twice each, and never between two axes. The norms then see each axis's
    // scale and bias but not the angles between the axes (their part in a norm is second order).
    let cycle = [(x, -90.0), (z, 90.0), (y, 90.0)];
    let mut faces = Vec::new();
    for _ in 0..4 {
        for (axis, deg) in cycle {
            faces.extend([Step::Turn(axis, deg, 2.0), Step::Hold(3.0)]);
        }
    }
    let errors = sessions::GyroErrors::consumer();
    let result = calibrate_imu(&sessions::session(&faces, &errors), &options);
    println!("the six faces alone: {result:?}");
    match &result {
        Err(ImuCalibError::AccelAxisUndetermined {
            sigma_pct,
            max_sigma_pct,
            ..
        }) => {
            // Measured: ±48 % (the y axis).
            assert!(*sigma_pct > 10.0 * max_sigma_pct, "{result:?}");
            let text = result.as_ref().expect_err("refused").to_string();
            assert!(text.contains("tilted halfway between"), "{text}");
        }
        other => panic!("{other:?}"),
    }
    // Tilted between the faces as well, as the refusal asks: determined.
    let mut tilted = faces;
    for (axis, deg) in [
        (x, 45.0),
        (y, 45.0),
        (x, 90.0),
        (y, 90.0),
        (z, 45.0),
        (x, 45.0),
    ] {
        tilted.extend([Step::Turn(axis, deg, 2.0), Step::Hold(3.0)]);
    }
    let cal = calibrate_imu(&sessions::session(&tilted, &errors), &options).expect("fitted");
    let sigma = cal.largest_sigma(options.gravity_m_per_s2);
    println!("and tilted between them: largest σ {:.3} %", sigma * 100.0);
    // Measured: 0.089 % (3 s holds, six tilted attitudes), a tenth of the bound.
    assert!(sigma < options.max_sigma / 5.0, "{sigma}");
}

#[test]
fn the_json_export_reads_back_as_the_correction_and_every_export_is_stable() {
    use imulab_core::calibration::imu::calibrate_imu_recordings;
    use imulab_core::calibration::imu::export::{ImuExportFormat, export, parse_json};
    let (out, _) = session(7, 12, 3.0);
    let cal = calibrate_imu(&out.samples, &ImuCalibOptions::default()).expect("calibrates");
    let read = parse_json(&export(&cal, ImuExportFormat::Json)).expect("reads back");
    let c = cal.correction();
    assert!((read.gyro_matrix - c.gyro_matrix).amax() < 1e-15);
    assert!((read.gyro_bias_rad_per_s - c.gyro_bias_rad_per_s).amax() < 1e-15);
    assert!((read.accel_bias_m_per_s2 - c.accel_bias_m_per_s2).amax() < 1e-12);
    assert!((read.accel_matrix - c.accel_matrix).amax() < 1e-15);
    for format in ImuExportFormat::ALL {
        assert_eq!(export(&cal, format), export(&cal, format), "{format:?}");
        assert_eq!(ImuExportFormat::from_name(format.name()), Some(format));
    }
    // The same recording twice is one fit over both: twice the still attitudes, the same
    // calibration to the fit's precision.
    let twice =
        calibrate_imu_recordings(&[&out.samples, &out.samples], &ImuCalibOptions::default())
            .expect("calibrates");
    assert_eq!(twice.still_intervals.len(), 2 * cal.still_intervals.len());
    assert_eq!(twice.still_intervals.last().map(|iv| iv.recording), Some(1));
    assert!((twice.gyro_matrix - cal.gyro_matrix).amax() < 1e-6);
    assert!((twice.turned_rad - 2.0 * cal.turned_rad).amax() < 1e-6);
    // Not a calibration: refused with the reason.
    assert!(parse_json("{\"hard_iron\": [1, 2, 3]}").is_err());
    let singular = export(&cal, ImuExportFormat::Json).replacen(
        "\"gyro_matrix\": [",
        "\"gyro_matrix\": [[0, 0, 0], [0, 0, 0], [0, 0, 0]], \"x\": [",
        1,
    );
    assert!(parse_json(&singular).is_err());
}

#[test]
fn the_noise_densities_and_the_bias_walk_are_estimated_from_the_still_intervals() {
    // What the Kalibr export writes: white-noise densities from consecutive differences in the
    // still intervals, the gyro bias walk from how the still intervals' mean rates differ
    // (after their own noise), against the simulator's MPU-6050 grade.
    for seed in [101, 102] {
        let (out, config) = session(seed, 16, 3.0);
        let cal = calibrate_imu(&out.samples, &ImuCalibOptions::default()).expect("calibrates");
        let n = &cal.noise;
        let gyro =
            n.gyro_noise_density_rad_per_s_sqrt_hz / config.gyro_noise_density_rad_per_s_sqrt_hz;
        let accel =
            n.accel_noise_density_m_per_s2_sqrt_hz / config.accel_noise_density_m_per_s2_sqrt_hz;
        let walk = n.gyro_bias_walk_rad_per_s_sqrt_s / config.gyro_bias_walk_rad_per_s_sqrt_s;
        println!(
            "seed {seed}: estimate / truth: gyro noise {gyro:.3}, accel noise {accel:.3}, gyro \
             bias walk {walk:.3}; rate {} Hz",
            n.rate_hz
        );
        // Measured on seeds 101 and 102 (printed above): noise densities within 0.7 % of the truth; the bias
        // walk 1.9× and 2.3× the truth (two minutes hold only about 16 differences of still
        // means, and what the means' own noise leaves is an upper estimate).
        assert!((gyro - 1.0).abs() < 0.02, "seed {seed}: gyro noise ×{gyro}");
        assert!(
            (accel - 1.0).abs() < 0.02,
            "seed {seed}: accel noise ×{accel}"
        );
        assert!(walk > 1.0 && walk < 4.0, "seed {seed}: bias walk ×{walk}");
        assert!((n.rate_hz - 100.0).abs() < 1e-6);
    }
}
