//! imulab's earth-frame low-pass of the accelerometer ([`EarthLowPass`]) against the published
//! formulas of the second-order Butterworth filter: the gain of the bilinear-transform filter,
//! `|H(e^{jωT})| = 1/√(1 + (tan(ωT/2)/tan(ω_c·T/2))⁴)`, which for `ωT ≪ 1` is the analogue
//! `1/√(1 + (ω/ω_c)⁴)`; the delay at low frequencies, `√2/ω_c = τ` (a ramp comes out `τ`
//! late); the running-mean start; and the turning of its state with the frame.

use imulab_core::filter::EarthLowPass;
use nalgebra::{UnitQuaternion, Vector3};

const TAU_SECS: f64 = 2.0;

/// Steady-state amplitude of the filter's response to `sin(ω t)` on each axis (phase-shifted per
/// axis), measured over whole periods after the transient has died away.
fn measured_gain(omega_rad_per_s: f64, dt_secs: f64) -> f64 {
    let mut lp = EarthLowPass::default();
    let period = std::f64::consts::TAU / omega_rad_per_s;
    let settle_secs = 40.0 * TAU_SECS + 2.0 * period;
    let n_settle = (settle_secs / dt_secs) as usize;
    let n_measure = ((10.0 * period).max(1.0) / dt_secs) as usize;
    let mut peak = 0.0_f64;
    for k in 0..n_settle + n_measure {
        let t = k as f64 * dt_secs;
        let x = Vector3::new(
            (omega_rad_per_s * t).sin(),
            (omega_rad_per_s * t + 1.0).sin(),
            (omega_rad_per_s * t + 2.0).sin(),
        );
        let y = lp.update(&x, TAU_SECS, dt_secs);
        if k >= n_settle {
            peak = peak.max(y.amax());
        }
    }
    peak
}

#[test]
fn the_gain_is_the_butterworth_filters() {
    let omega_c = std::f64::consts::SQRT_2 / TAU_SECS;
    for &dt in &[0.0035, 0.01, 0.05] {
        for &ratio in &[0.25, 1.0, 3.0, 10.0] {
            let omega = ratio * omega_c;
            let measured = measured_gain(omega, dt);
            let warped = (omega * dt / 2.0).tan() / (omega_c * dt / 2.0).tan();
            let digital = 1.0 / (1.0 + warped.powi(4)).sqrt();
            let analogue = 1.0 / (1.0 + ratio.powi(4)).sqrt();
            // The sampled peak misses the true one by at most 1 − cos(ω·dt/2).
            let sampling = 1.0 - (omega * dt / 2.0).cos();
            assert!(
                (measured - digital).abs() <= digital * (sampling + 1e-6) + 1e-9,
                "dt {dt}, ω/ω_c {ratio}: gain {measured} against {digital}"
            );
            if omega * dt < 0.1 {
                assert!(
                    (digital / analogue - 1.0).abs() < 0.01,
                    "dt {dt}, ω/ω_c {ratio}: {digital} against the analogue {analogue}"
                );
            }
        }
    }
    // Against a first-order low-pass of the same delay τ: a linear acceleration at 1 Hz is
    // attenuated to ≈ (ω_c/ω)² = 2/(ω·τ)² ≈ 1/79 here, not ≈ 1/(ω·τ) ≈ 1/13.
    let at_1_hz = measured_gain(std::f64::consts::TAU, 0.0035);
    assert!(at_1_hz < 1.0 / 75.0, "gain at 1 Hz {at_1_hz}");
}

#[test]
fn a_ramp_comes_out_tau_late() {
    let dt = 0.0035;
    let mut lp = EarthLowPass::default();
    let mut last = Vector3::zeros();
    let n = (60.0 / dt) as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        last = lp.update(&Vector3::new(t, -2.0 * t, 0.5), TAU_SECS, dt);
    }
    let t_end = (n - 1) as f64 * dt;
    // y = t − τ for a unit ramp: the delay at 0 Hz is √2/ω_c = τ (the bilinear transform keeps
    // it to O((ω_c·dt)²)).
    assert!(
        (t_end - last.x - TAU_SECS).abs() < 1e-5,
        "x lags {}",
        t_end - last.x
    );
    assert!(
        (2.0 * t_end + last.y - 2.0 * TAU_SECS).abs() < 2e-5,
        "y lags {}",
        (-2.0 * t_end - last.y) / -2.0
    );
    // A constant passes, to the filter's rounding: with poles near z = 1 its state carries
    // ≈ ε/(ω_c·dt)² of relative rounding error (ε = 2.2e-16; ≈ 1e-10 here).
    assert!(
        (last.z - 0.5).abs() < 1e-9 * 0.5,
        "a constant passes: {}",
        last.z
    );
}

#[test]
fn the_start_is_a_running_mean_then_the_filter_continues_without_a_step() {
    let dt = 0.01;
    let mut lp = EarthLowPass::default();
    let g = Vector3::new(0.1, -0.2, 9.8);
    // Readings alternating about g: the running mean is their mean so far.
    let mut sum = Vector3::zeros();
    let mut k = 0;
    while !lp.running() {
        let x = g + Vector3::new(1.0, -1.0, 0.5) * if k % 2 == 0 { 1.0 } else { -1.0 };
        let y = lp.update(&x, TAU_SECS, dt);
        sum += x;
        k += 1;
        if !lp.running() {
            assert!(
                (y - sum / f64::from(k)).norm() < 1e-12,
                "reading {k}: {y} is not the mean"
            );
        }
    }
    assert!(
        (f64::from(k) * dt - TAU_SECS).abs() <= dt + 1e-9,
        "the mean ran {k} readings"
    );
    // Started in its steady state for the mean: a constant input stays put.
    let mut lp_const = EarthLowPass::default();
    for _ in 0..10_000 {
        let y = lp_const.update(&g, TAU_SECS, dt);
        // To the rounding of the filter's state (see `a_ramp_comes_out_tau_late`).
        assert!(
            (y - g).norm() < 1e-9 * g.norm(),
            "a constant input moved to {y}"
        );
    }
}

#[test]
fn turning_the_state_is_turning_the_frame() {
    let dt = 0.005;
    let turn = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
    let input = |k: usize| {
        let t = k as f64 * dt;
        Vector3::new(
            (1.3 * t).sin(),
            0.5 * (0.7 * t).cos(),
            9.8 + 0.2 * (2.1 * t).sin(),
        )
    };
    let mut a = EarthLowPass::default();
    let mut b = EarthLowPass::default();
    // Half before the turn, half after (both in the running-mean start and in the filter).
    for &split in &[100, 2_000] {
        for k in 0..split {
            a.update(&input(k), TAU_SECS, dt);
            b.update(&input(k), TAU_SECS, dt);
        }
        b.rotate(&turn);
        for k in split..split + 3_000 {
            let ya = a.update(&input(k), TAU_SECS, dt);
            let yb = b.update(&(turn * input(k)), TAU_SECS, dt);
            // Equal to the rounding of the filter's state (see `a_ramp_comes_out_tau_late`).
            let d = (turn * ya - yb).norm();
            assert!(d < 1e-9 * yb.norm(), "sample {k}: differs by {d:e}");
        }
        a = EarthLowPass::default();
        b = EarthLowPass::default();
    }
}

#[test]
fn a_delay_shorter_than_the_time_step_stays_stable() {
    // ω_c·dt/2 far beyond π/2, where tan would turn the filter unstable: the cut-off is held
    // below the Nyquist frequency and the filter all but passes its input.
    let mut lp = EarthLowPass::default();
    for k in 0..10_000 {
        let x = Vector3::new((f64::from(k) * 0.7).sin(), 1.0, -9.8);
        let y = lp.update(&x, 1e-3, 0.5);
        assert!(
            y.iter().all(|v| v.is_finite()) && (y - x).amax() < 2.5,
            "sample {k}: {y} for {x}"
        );
    }
}
