//! imulab's 9D heading scale state (`MagState::heading_scale_error`, prior
//! `heading_scale_sigma_init`) on simulated recordings with a known gyro scale error: fast turning
//! with a gyro that reads every axis too high makes the 6D heading drift by the scale error
//! times the angle turned about the vertical; the 9D filter learns part of that error (under
//! half) from the magnetometer and its heading error falls, and without a scale error it learns
//! nothing.

use imulab_core::filter::{Imulab, ImulabParams, metrics, run_filter};
use imulab_core::formats::reference::reference_from_truth;
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{MotionConfig, RestPeriod, SimConfig, SimOutput, simulate};
use nalgebra::Vector3;

/// The simulated gyro's scale error, the same on every axis (so the heading drift is exactly
/// the scale error times the angle turned about the vertical): +5 ‰.
const SCALE: f64 = 0.005;

/// 180 s at 100 Hz, 5 s rest at the start, fast turning (up to 2 rad/s per axis, mostly
/// steady rates, so the body keeps turning one way), default noise.
fn config(seed: u64, scale: f64) -> SimConfig {
    SimConfig {
        duration_secs: 180.0,
        seed,
        gyro_scale_error: Vector3::repeat(scale),
        initial_earth_from_body: quat_from_ypr(0.4, 0.1, -0.2),
        motion: MotionConfig {
            amplitude_rad_per_s: 2.0,
            steady_fraction: 0.7,
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 5.0,
            }],
            ..MotionConfig::default()
        },
        ..SimConfig::default()
    }
}

/// The defaults (BROAD's gyro noise, prior 2 ‰) with the given prior of the heading scale
/// state (0: off), and without the bias measurements in motion: with the steady rates of this
/// motion a scale error `s` turns the body exactly as a bias `s·ω` would (a body turning at a
/// constant body rate turns about a fixed earth axis), so with them on the bias estimate takes
/// the drift (with the defaults the scale state's share is small);
/// off, the scale state has it all, which is the mechanism tested here.
fn params(sigma: f64) -> ImulabParams {
    ImulabParams {
        heading_scale_sigma_init: sigma,
        heading_bias_noise_rad_per_sqrt_s: 0.0,
        motion_bias_noise_rad_per_sqrt_s: 0.0,
        ..ImulabParams::default()
    }
}

/// 9D total RMSE (degrees, no alignment) after the first rest, and the final estimate of the
/// heading scale error.
fn run(out: &SimOutput, params: &ImulabParams) -> (f64, f64) {
    let mut f = Imulab::new(*params).expect("valid parameters");
    let est = run_filter(&mut f, &out.samples);
    let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
    let reference = reference_from_truth(&times, &out.truth.earth_from_body, 5.0);
    let e = metrics::broad_errors(&est, &reference, false).expect("samples scored");
    (
        e.total_rms_rad.to_degrees(),
        f.state().mag.heading_scale_error,
    )
}

#[test]
fn heading_scale_state_learns_under_half_of_a_known_scale_error_and_cuts_the_drift() {
    for seed in [1, 2] {
        let out = simulate(&config(seed, SCALE)).expect("valid config");
        let (e_off, s_off) = run(&out, &params(0.0));
        let (e_on, s) = run(
            &out,
            &params(ImulabParams::default().heading_scale_sigma_init),
        );
        eprintln!(
            "seed {seed}: s = {:.2} ‰ (truth 5), 9D total {e_on:.3}° (state off {e_off:.3}°)",
            s * 1e3
        );
        assert!(s_off.abs() < 1e-15, "state off: no estimate, {s_off}");
        // The estimate is biased low: measured s = 1.91–2.02 ‰ of the true 5 ‰ (0.38–0.40×)
        // at the default prior (2 ‰), and no more than 2.28–2.42 ‰ with priors of 5, 10 and
        // 20 ‰: it is not the prior that holds it back (why it is low is not yet known). What
        // it learns still cuts the error: 0.65–0.71× the error with the state off.
        assert!(
            s > 0.3 * SCALE && s < 0.5 * SCALE,
            "seed {seed}: s = {:.2} ‰ of 5 ‰",
            s * 1e3
        );
        assert!(e_on < 0.8 * e_off, "seed {seed}: {e_on:.3}° vs {e_off:.3}°");
    }
}

#[test]
fn no_spurious_heading_scale_without_a_scale_error() {
    for seed in [1, 2] {
        let out = simulate(&config(seed, 0.0)).expect("valid config");
        let (e_off, _) = run(&out, &params(0.0));
        let (e_on, s) = run(
            &out,
            &params(ImulabParams::default().heading_scale_sigma_init),
        );
        eprintln!(
            "seed {seed}: s = {:.3} ‰, {e_on:.3}° vs {e_off:.3}°",
            s * 1e3
        );
        assert!(s.abs() < 1e-3, "seed {seed}: spurious scale {s}");
        assert!(
            e_on < 1.2 * e_off + 0.05,
            "seed {seed}: {e_on:.3}° vs {e_off:.3}°"
        );
    }
}

/// The offline smoother's heading (`filter::offline`): the forward pass's heading offset lags
/// the ramp the scale error drives; run backwards over the same 6D track the lag has the
/// other sign, and the two-filter fusion of the offset takes part of it out (the test prints
/// both errors per seed; the bounds below leave room for the filter's changes).
/// Heading and total error against the simulator's truth, after the first rest.
#[test]
fn the_offline_heading_takes_the_lag_out_of_a_drifting_turn() {
    use imulab_core::filter::offline;
    for seed in [1, 2] {
        let out = simulate(&config(seed, SCALE)).expect("valid config");
        let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
        let reference = reference_from_truth(&times, &out.truth.earth_from_body, 5.0);
        let mut f = Imulab::new(ImulabParams::default()).expect("valid parameters");
        let online = run_filter(&mut f, &out.samples);
        let smoothed = offline::smooth("imulab", true, &out.samples).expect("smooths");
        let e_on = metrics::broad_errors(&online, &reference, false).expect("scored");
        let e_off = metrics::broad_errors(&smoothed, &reference, false).expect("scored");
        let deg = f64::to_degrees;
        eprintln!(
            "seed {seed}: heading online {:.3}° offline {:.3}°, total {:.3}° / {:.3}°",
            deg(e_on.heading_rms_rad),
            deg(e_off.heading_rms_rad),
            deg(e_on.total_rms_rad),
            deg(e_off.total_rms_rad)
        );
        assert!(
            e_off.heading_rms_rad < 0.85 * e_on.heading_rms_rad,
            "seed {seed}: offline heading {:.3}° vs online {:.3}°",
            deg(e_off.heading_rms_rad),
            deg(e_on.heading_rms_rad)
        );
        assert!(e_off.total_rms_rad < 0.8 * e_on.total_rms_rad);
    }
}
