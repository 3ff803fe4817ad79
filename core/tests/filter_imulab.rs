//! imulab's own filter on simulated recordings with known truth: gyro bias, rest, magnetic
//! disturbances and linear-acceleration episodes with known timing (the simulator's
//! `mag_disturbances` / `linear_accel_episodes`), bad input, and the offline smoother.
//! Errors are BROAD's metrics ([`imulab_core::filter::metrics`]) against the simulator's truth.

use imulab_core::filter::{
    Imulab, ImulabParams, Mahony, OrientationFilter, build_filter, feed_sample, metrics, offline,
    run_filter,
};
use imulab_core::formats::ImuSample;
use imulab_core::formats::reference::reference_from_truth;
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{
    LinearAccelEpisode, MagDisturbance, MotionConfig, RestPeriod, SimConfig, SimOutput, simulate,
};
use nalgebra::{UnitQuaternion, Vector3};

const BIAS: Vector3<f64> = Vector3::new(0.008, -0.012, 0.01); // rad/s: 0.46, −0.69, 0.57 °/s

/// 60 s at 100 Hz: 5 s rest at the start, a rest at 30–34 s, gyro bias, default noise.
fn config(seed: u64) -> SimConfig {
    SimConfig {
        duration_secs: 60.0,
        seed,
        gyro_bias_rad_per_s: BIAS,
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        motion: MotionConfig {
            rest_periods: vec![
                RestPeriod {
                    start_secs: 0.0,
                    duration_secs: 5.0,
                },
                RestPeriod {
                    start_secs: 30.0,
                    duration_secs: 4.0,
                },
            ],
            ..MotionConfig::default()
        },
        ..SimConfig::default()
    }
}

fn sim(c: &SimConfig) -> SimOutput {
    simulate(c).expect("valid config")
}

/// BROAD errors (degrees: total, heading, inclination) from `from_secs` on.
fn errors(est: &[UnitQuaternion<f64>], out: &SimOutput, from_secs: f64, six_d: bool) -> [f64; 3] {
    let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
    let reference = reference_from_truth(&times, &out.truth.earth_from_body, from_secs);
    let e = metrics::broad_errors(est, &reference, six_d).expect("samples scored");
    [
        e.total_rms_rad.to_degrees(),
        e.heading_rms_rad.to_degrees(),
        e.inclination_rms_rad.to_degrees(),
    ]
}

fn imulab(use_mag: bool) -> Imulab {
    Imulab::new(ImulabParams {
        use_mag,
        ..ImulabParams::default()
    })
    .expect("default parameters are valid")
}

/// Run and also collect internals per sample.
fn run_with_internals(
    f: &mut Imulab,
    samples: &[ImuSample],
) -> (
    Vec<UnitQuaternion<f64>>,
    Vec<imulab_core::filter::FilterInternals>,
) {
    let mut qs = Vec::new();
    let mut internals = Vec::new();
    let mut prev: Option<f64> = None;
    for s in samples {
        feed_sample(f, s, &mut prev);
        qs.push(f.earth_from_body());
        internals.push(f.internals());
    }
    (qs, internals)
}

#[test]
fn learns_the_bias_at_rest_and_in_motion_and_tracks_the_truth() {
    for seed in [1, 2] {
        let out = sim(&config(seed));
        let mut f9 = imulab(true);
        let (est9, internals) = run_with_internals(&mut f9, &out.samples);
        let e9 = errors(&est9, &out, 5.0, false);
        let est6 = run_filter(&mut imulab(false), &out.samples);
        let e6 = errors(&est6, &out, 5.0, true);
        let bias = internals
            .last()
            .and_then(|i| i.gyro_bias_rad_per_s)
            .expect("bias");
        let bias_err = (bias - BIAS).norm().to_degrees();
        println!(
            "seed {seed}: 9D total {:.3}° (heading {:.3}°, incl {:.3}°); 6D total {:.3}°, incl \
             {:.3}°; bias error {bias_err:.4} °/s",
            e9[0], e9[1], e9[2], e6[0], e6[2]
        );
        // Measured (seeds 1, 2): 9D total 0.137–0.154°, inclination 0.029–0.033° (9D and 6D),
        // 6D total 0.053–0.062°, bias error 0.0096–0.0106 °/s; the bounds are 2.4–3× those.
        assert!(e9[0] < 0.4, "9D total {}", e9[0]);
        assert!(e9[2] < 0.1, "9D inclination {}", e9[2]);
        assert!(e6[2] < 0.1, "6D inclination {}", e6[2]);
        assert!(e6[0] < 0.15, "6D total {}", e6[0]);
        assert!(bias_err < 0.025, "bias error {bias_err} °/s");
        // Rest found in the rests (after rest_min_secs), not in motion.
        let rest_at = |t: f64| internals[(t * 100.0) as usize].rest == Some(true);
        assert!(rest_at(3.5) && rest_at(33.0), "rest not detected");
        assert!(!rest_at(15.0) && !rest_at(45.0), "rest detected in motion");
    }
}

#[test]
fn converges_fast_from_an_unknown_start() {
    // Bias learnt within the 5 s rest: 0.5 s after the motion starts the error is small.
    let out = sim(&config(3));
    let est = run_filter(&mut imulab(true), &out.samples);
    let e = errors(&est[..700], &out, 5.0, false);
    println!("first 2 s of motion: total {:.3}°", e[0]);
    assert!(e[0] < 1.0, "{}", e[0]);
}

#[test]
fn rejects_a_magnetic_disturbance_with_known_timing() {
    let mut c = config(4);
    // A 30 µT field pointing east (a magnet nearby) from 12 s to 27 s.
    c.mag_disturbances = vec![MagDisturbance {
        start_secs: 12.0,
        duration_secs: 15.0,
        field_ned_ut: Vector3::new(0.0, 30.0, 0.0),
    }];
    let out = sim(&c);
    let mut f = imulab(true);
    let (est, internals) = run_with_internals(&mut f, &out.samples);
    let e = errors(&est, &out, 5.0, false);
    let mahony = run_filter(&mut Mahony::default(), &out.samples);
    let em = errors(&mahony, &out, 5.0, false);
    let inside: Vec<bool> = internals
        .iter()
        .zip(&out.truth.mag_disturbed)
        .filter(|(_, d)| **d)
        .map(|(i, _)| i.mag_disturbed == Some(true))
        .collect();
    let outside_flagged = internals
        .iter()
        .zip(&out.truth.mag_disturbed)
        .filter(|(i, d)| !**d && i.mag_disturbed == Some(true))
        .count();
    let detected = inside.iter().filter(|x| **x).count() as f64 / inside.len() as f64;
    println!(
        "mag disturbance: imulab heading {:.3}° total {:.3}°, Mahony heading {:.3}°; detected \
         {:.1} % of the disturbed samples, {outside_flagged} false alarms",
        e[1],
        e[0],
        em[1],
        100.0 * detected
    );
    assert!(detected > 0.95, "detected {detected}");
    assert!(outside_flagged < 50, "{outside_flagged} false alarms");
    // Measured: heading 0.140° (Mahony 29.9°).
    assert!(e[1] < 0.35, "heading {}", e[1]);
    assert!(e[1] < 0.25 * em[1], "imulab {} vs Mahony {}", e[1], em[1]);
}

#[test]
fn keeps_the_inclination_through_linear_acceleration() {
    let mut c = config(5);
    // Shaken horizontally at 2 Hz, 4 m/s² peak, 15–25 s; vertically 1 Hz, 3 m/s², 40–48 s.
    c.linear_accel_episodes = vec![
        LinearAccelEpisode {
            start_secs: 15.0,
            duration_secs: 10.0,
            amplitude_m_per_s2: 4.0,
            frequency_hz: 2.0,
            direction_ned: Vector3::new(1.0, 1.0, 0.0),
        },
        LinearAccelEpisode {
            start_secs: 40.0,
            duration_secs: 8.0,
            amplitude_m_per_s2: 3.0,
            frequency_hz: 1.0,
            direction_ned: Vector3::z(),
        },
    ];
    let out = sim(&c);
    let est = run_filter(&mut imulab(false), &out.samples);
    let e = errors(&est, &out, 5.0, true);
    let mahony = run_filter(
        build_filter("mahony", false).expect("mahony").as_mut(),
        &out.samples,
    );
    let em = errors(&mahony, &out, 5.0, true);
    println!(
        "linear acceleration: imulab 6D inclination {:.3}°, Mahony {:.3}°",
        e[2], em[2]
    );
    // Measured: 6D inclination 0.192° (Mahony 0.693°).
    assert!(e[2] < 0.45, "inclination {}", e[2]);
    assert!(e[2] < 0.5 * em[2], "imulab {} vs Mahony {}", e[2], em[2]);
}

#[test]
fn skips_bad_input_and_counts_it() {
    let out = sim(&config(6));
    let mut samples = out.samples.clone();
    for k in (700..5000).step_by(97) {
        samples[k].gyro_rad_per_s = Some(Vector3::new(f64::NAN, 0.0, 0.0));
    }
    for k in (800..5000).step_by(89) {
        samples[k].accel_m_per_s2 = Some(Vector3::new(f64::INFINITY, 0.0, 0.0));
        samples[k].mag_ut = Some(Vector3::zeros());
    }
    let mut f = imulab(true);
    let est = run_filter(&mut f, &samples);
    assert!(est.iter().all(|q| q.coords.iter().all(|x| x.is_finite())));
    let stats = f.stats();
    assert!(stats.skipped_non_finite > 40);
    assert!(stats.rejected_accel > 40 && stats.rejected_mag > 40);
    let e = errors(&est, &out, 5.0, false);
    assert!(e[0] < 1.0, "{}", e[0]);
    // Parameters: every one round-trips, out-of-range values are refused.
    for p in f.parameters() {
        assert!(f.set_parameter(p.name, p.default).is_ok(), "{}", p.name);
        assert!(f.set_parameter(p.name, f64::NAN).is_err());
        assert!(!p.doc.is_empty() && p.min <= p.default && p.default <= p.max);
    }
    assert!(f.set_parameter("nonsense", 1.0).is_err());
    // Odd dt and empty input never panic.
    f.update(-1.0, Vector3::zeros(), None, None);
    f.update(f64::NAN, Vector3::zeros(), None, None);
    f.update(1e9, Vector3::zeros(), None, None);
    assert!(run_filter(&mut imulab(true), &[]).is_empty());
}

#[test]
fn offline_smoothing_removes_the_start_up_error() {
    // No initial rest: the online filter must learn the bias in motion.
    let mut c = config(7);
    c.motion.rest_periods.clear();
    let out = sim(&c);
    let online = run_filter(&mut imulab(true), &out.samples);
    let smoothed = offline::smooth("imulab", true, &out.samples).expect("smooths");
    let (e_on, e_off) = (
        errors(&online, &out, 0.0, false),
        errors(&smoothed, &out, 0.0, false),
    );
    let first_on = errors(&online[..1500], &out, 0.0, false);
    let first_off = errors(&smoothed[..1500], &out, 0.0, false);
    println!(
        "offline: total {:.3}° vs online {:.3}°; first 15 s {:.3}° vs {:.3}°",
        e_off[0], e_on[0], first_off[0], first_on[0]
    );
    assert_eq!(smoothed.len(), out.samples.len());
    // The start-up ramp of the earth-frame low-pass (`accel_lp_ramp_secs`) removes most of the
    // online filter's start-up error itself, so the smoother's whole run and start are now
    // about the online filter's, and both are well below what they were without the ramp.
    // (Measured: offline total 0.284° against online 0.280°, first 15 s 0.560° against
    // 0.536°; without the ramp 0.391° against 0.626° and 0.706° against 1.063°. What is left
    // of the smoother's start is the heading of the forward pass's 6D track while its bias was
    // still unknown.)
    assert!(
        e_off[0] < 1.05 * e_on[0] && e_off[0] < 0.35,
        "offline {} online {}",
        e_off[0],
        e_on[0]
    );
    assert!(
        first_off[0] < 0.65 && first_off[0] < 1.1 * first_on[0],
        "start {} online start {}",
        first_off[0],
        first_on[0]
    );
    // Other filters smooth too (forward–backward blend), and unknown names are errors.
    let m = offline::smooth("mahony", true, &out.samples).expect("mahony smooths");
    assert_eq!(m.len(), out.samples.len());
    assert!(offline::smooth("nope", true, &out.samples).is_err());
}

/// A live session: the magnetometer is uncalibrated (hard and soft iron) for the first 15 s,
/// then the first fit comes in and the readings are corrected. Told of the change
/// (`mag_calibration_changed`), imulab re-acquires the field at once; not told, it takes the
/// corrected field for a disturbance until `mag_new_field_secs` have passed.
#[test]
fn re_acquires_the_field_when_the_calibration_changes() {
    let mut c = config(7);
    c.hard_iron_ut = Vector3::new(20.0, -12.0, 35.0);
    c.soft_iron = nalgebra::Matrix3::new(1.08, 0.04, -0.02, 0.04, 0.95, 0.03, -0.02, 0.03, 1.0);
    let out = sim(&c);
    let switch_secs = 15.0;
    // The readings as the app gives them: raw before the fit, corrected after (the simulator's
    // model: m_cal = soft_iron · (m_raw − hard_iron) is the true body field).
    let given: Vec<ImuSample> = out
        .samples
        .iter()
        .map(|s| {
            let mut s = *s;
            if s.time_secs >= switch_secs {
                s.mag_ut = s.mag_ut.map(|m| c.soft_iron * (m - c.hard_iron_ut));
            }
            s
        })
        .collect();
    let run = |tell: bool| {
        let mut f = imulab(true);
        let mut told = false;
        let mut prev: Option<f64> = None;
        let mut est = Vec::with_capacity(given.len());
        for s in &given {
            if tell && !told && s.time_secs >= switch_secs {
                f.mag_calibration_changed();
                told = true;
            }
            feed_sample(&mut f, s, &mut prev);
            est.push(f.earth_from_body());
        }
        est
    };
    // Scored from 3 s after the fit to 10 s after it.
    let window = |est: &[UnitQuaternion<f64>]| {
        let end = given
            .iter()
            .position(|s| s.time_secs >= switch_secs + 10.0)
            .unwrap_or(given.len());
        let times: Vec<f64> = given[..end].iter().map(|s| s.time_secs).collect();
        let truth = out
            .truth
            .earth_from_body
            .get(..end)
            .expect("truth per sample");
        let reference = reference_from_truth(&times, truth, switch_secs + 3.0);
        let e = metrics::broad_errors(&est[..end], &reference, false).expect("samples scored");
        [e.total_rms_rad.to_degrees(), e.heading_rms_rad.to_degrees()]
    };
    let told = window(&run(true));
    let not_told = window(&run(false));
    println!(
        "calibration change at {switch_secs} s: heading error 3–10 s after it {:.2}° told, \
         {:.2}° not told",
        told[1], not_told[1]
    );
    // Measured 0.05° told against 19.8° not told.
    assert!(told[1] < 0.15, "heading {:.2}° after the fit", told[1]);
    assert!(
        told[1] < not_told[1],
        "told {:.2}° vs not told {:.2}°",
        told[1],
        not_told[1]
    );
}
