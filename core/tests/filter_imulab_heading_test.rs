//! imulab's magnetometer heading test (`mag_heading_th_rad`, `mag_recovery_secs`) on simulated
//! recordings with known truth: a field turned in direction with its norm and dip unchanged,
//! which the norm and dip tests cannot see, is rejected; a wrong heading estimate recovers once
//! the disagreement has outlasted the recovery time; the offline smoother runs with the test on
//! (`offline::OFFLINE_MAG_HEADING_TH_RAD`) and gains from it. Errors against the simulator's
//! truth.

use imulab_core::filter::{Imulab, ImulabParams, metrics, offline, run_filter};
use imulab_core::formats::ImuSample;
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{MagDisturbance, MotionConfig, RestPeriod, SimConfig, SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::PI;

const BIAS: Vector3<f64> = Vector3::new(0.008, -0.012, 0.01); // rad/s
const TURN_RAD: f64 = 30.0 * PI / 180.0;

/// 60 s at 100 Hz, 5 s rest at the start, gyro bias, default noise; with `disturbed`, from 20 s
/// to 28 s an earth-fixed extra field that turns the field's horizontal part by 30° about the
/// vertical and leaves its norm and dip as they were.
fn config(seed: u64, disturbed: bool) -> SimConfig {
    let mut c = SimConfig {
        duration_secs: 60.0,
        seed,
        gyro_bias_rad_per_s: BIAS,
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        motion: MotionConfig {
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 5.0,
            }],
            ..MotionConfig::default()
        },
        ..SimConfig::default()
    };
    if disturbed {
        let f = c.field_ned_ut();
        let turned = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), TURN_RAD) * f;
        c.mag_disturbances = vec![MagDisturbance {
            start_secs: 20.0,
            duration_secs: 8.0,
            field_ned_ut: turned - f,
        }];
    }
    c
}

/// RMS of BROAD's heading error (degrees) over `[from_secs, to_secs)`.
fn heading_rms_deg(
    est: &[UnitQuaternion<f64>],
    out: &SimOutput,
    from_secs: f64,
    to_secs: f64,
) -> f64 {
    let (sum, n) = est
        .iter()
        .zip(&out.truth.earth_from_body)
        .zip(&out.samples)
        .filter(|(_, s)| s.time_secs >= from_secs && s.time_secs < to_secs)
        .fold((0.0, 0usize), |(sum, n), ((q, t), _)| {
            let h = metrics::signed_heading_error(&(q * t.inverse()));
            (sum + h * h, n + 1)
        });
    assert!(n > 0, "no samples in [{from_secs}, {to_secs})");
    (sum / n as f64).sqrt().to_degrees()
}

fn with_test() -> ImulabParams {
    ImulabParams {
        mag_heading_th_rad: offline::OFFLINE_MAG_HEADING_TH_RAD,
        mag_recovery_secs: offline::OFFLINE_MAG_RECOVERY_SECS,
        ..ImulabParams::default()
    }
}

/// Run `f` over `samples` with [`run_filter`], calling `at(f)` just before the first sample at
/// or after `at_secs`. The second run starts one sample early: that sample, fed again with
/// `dt_secs` 0, changes nothing, and gives the next its true time step.
fn run_with_hook(
    f: &mut Imulab,
    samples: &[ImuSample],
    at_secs: f64,
    at: impl Fn(&mut Imulab),
) -> Vec<UnitQuaternion<f64>> {
    let k = samples
        .iter()
        .position(|s| s.time_secs >= at_secs)
        .unwrap_or(samples.len())
        .max(1);
    let mut out = run_filter(f, &samples[..k]);
    at(f);
    out.extend(run_filter(f, &samples[k - 1..]).into_iter().skip(1));
    out
}

#[test]
fn the_heading_test_rejects_a_turned_field_the_norm_and_dip_tests_cannot_see() {
    for seed in [1, 2] {
        let out = simulate(&config(seed, true)).expect("valid config");
        let off = run_filter(
            &mut Imulab::new(ImulabParams::default()).expect("defaults are valid"),
            &out.samples,
        );
        let on = run_filter(&mut Imulab::new(with_test()).expect("valid"), &out.samples);
        let (e_off, e_on) = (
            heading_rms_deg(&off, &out, 20.0, 40.0),
            heading_rms_deg(&on, &out, 20.0, 40.0),
        );
        let before = heading_rms_deg(&on, &out, 6.0, 20.0);
        println!(
            "seed {seed}: heading RMS 20–40 s, test off {e_off:.2}°, on {e_on:.2}° (6–20 s \
             {before:.2}°)"
        );
        // Off, the estimate follows the turned field (τ 10 s: ≈ 16° after 8 s).
        assert!(e_off > 5.0, "seed {seed}: {e_off}");
        // Measured on: 0.08° and 0.02° (seeds 1, 2), off 10.3° and 10.4°.
        assert!(e_on < 0.25, "seed {seed}: {e_on}");
        assert!(e_on < 0.2 * e_off, "seed {seed}: {e_on} vs {e_off}");
    }
}

#[test]
fn the_heading_test_gives_way_to_the_readings_after_the_recovery_time() {
    let out = simulate(&config(3, false)).expect("valid config");
    let p = with_test();
    let mut f = Imulab::new(p).expect("valid");
    // At 20 s the estimate is turned 40° away from the truth: every reading disagrees by 40°.
    let est = run_with_hook(&mut f, &out.samples, 20.0, |f| {
        let mut mag = f.state().mag;
        mag.heading_offset_rad += 40f64.to_radians();
        f.set_mag_state(mag);
    });
    let held = heading_rms_deg(&est, &out, 21.0, 20.0 + p.mag_recovery_secs - 0.5);
    let end = heading_rms_deg(&est, &out, 55.0, 60.0);
    println!("heading RMS while the test holds {held:.2}°, 55–60 s {end:.2}°");
    // Held: the readings were rejected (the gyro alone keeps the wrong heading).
    assert!(held > 37.0, "{held}");
    // Then used again: the heading converges at the filter's rate (τ = 10 s; ≈ 2.7 time
    // constants after the recovery began, e^−2.7 ≈ 0.07, measured 0.096 of the 40°).
    assert!(end < 0.15 * held, "{end} vs {held}");
    assert!(!f.state().mag.heading_rejected);
}

#[test]
fn the_offline_smoother_uses_the_heading_test() {
    for seed in [4, 5] {
        let out = simulate(&config(seed, true)).expect("valid config");
        let smoothed = offline::smooth("imulab", true, &out.samples).expect("smooths");
        let without = offline::smooth_with_params(
            "imulab",
            true,
            &out.samples,
            &[("mag_heading_th_rad".to_owned(), PI)],
        )
        .expect("smooths");
        let (e, e_without) = (
            heading_rms_deg(&smoothed, &out, 15.0, 40.0),
            heading_rms_deg(&without, &out, 15.0, 40.0),
        );
        println!("seed {seed}: offline heading RMS 15–40 s {e:.2}° (test off {e_without:.2}°)");
        // Measured 0.04° and 0.02° (seeds 4, 5), 8.2° without the test.
        assert!(e < 0.12, "seed {seed}: {e}");
        assert!(e < 0.25 * e_without, "seed {seed}: {e} vs {e_without}");
    }
}
