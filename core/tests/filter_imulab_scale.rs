//! imulab's gyro scale-factor states (`gyro_scale_sigma_init`) on simulated recordings with a
//! known per-axis gyro scale error (the simulator's `gyro_scale_error`): the 6D filter estimates
//! it through the accelerometer, its 6D error falls, a scale-free gyro gives no spurious
//! estimate, the rate gate holds the estimate, the states are off by default and 9D never uses
//! them; and the simulator applies the scale error as documented.

use imulab_core::filter::{Imulab, ImulabParams, OrientationFilter, metrics, run_filter};
use imulab_core::formats::reference::reference_from_truth;
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{MotionConfig, RestPeriod, SimConfig, SimOutput, simulate};
use nalgebra::{UnitQuaternion, Vector3};

/// The simulated gyro's scale errors: +6 ‰, −4 ‰, +5 ‰.
const SCALE: Vector3<f64> = Vector3::new(0.006, -0.004, 0.005);
const BIAS: Vector3<f64> = Vector3::new(0.008, -0.012, 0.01); // rad/s

/// 240 s at 100 Hz, 5 s rest at the start, slow tumbling (≤ 0.6 rad/s per axis), gyro bias and
/// the given scale error, default noise.
fn config(seed: u64, scale: Vector3<f64>) -> SimConfig {
    SimConfig {
        duration_secs: 240.0,
        seed,
        gyro_bias_rad_per_s: BIAS,
        gyro_scale_error: scale,
        initial_earth_from_body: quat_from_ypr(0.7, 0.2, -0.3),
        motion: MotionConfig {
            amplitude_rad_per_s: 0.6,
            rest_periods: vec![RestPeriod {
                start_secs: 0.0,
                duration_secs: 5.0,
            }],
            ..MotionConfig::default()
        },
        ..SimConfig::default()
    }
}

/// BROAD's 6D total RMSE (degrees) after the first rest.
fn total_6d_deg(est: &[UnitQuaternion<f64>], out: &SimOutput) -> f64 {
    let times: Vec<f64> = out.samples.iter().map(|s| s.time_secs).collect();
    let reference = reference_from_truth(&times, &out.truth.earth_from_body, 5.0);
    metrics::broad_errors(est, &reference, true)
        .expect("samples scored")
        .total_rms_rad
        .to_degrees()
}

/// Run a 6D or 9D imulab with the given parameters; the estimate and the final scale errors.
fn run(out: &SimOutput, params: &ImulabParams) -> (f64, Vector3<f64>) {
    let mut f = Imulab::new(*params).expect("valid parameters");
    let est = run_filter(&mut f, &out.samples);
    (total_6d_deg(&est, out), f.state().gyro_scale_error)
}

/// A filter matched to the simulated sensor (its gyro noise near the simulator's, not BROAD's
/// inflated default), with the scale states on and a wide initial uncertainty, and the slower
/// tilt correction the states need (`accel_noise_rad_sqrt_s` 0.012 rather than the default
/// 0.0005, with which the accelerometer corrects the tilt error a scale error builds up within a
/// fraction of a second, before the states can read it — seed 1 found z at −0.2 ‰ instead of
/// +5 ‰).
fn matched(sigma: f64) -> ImulabParams {
    ImulabParams {
        use_mag: false,
        gyro_noise_rad_per_s_sqrt_hz: 0.002,
        gyro_scale_sigma_init: sigma,
        accel_noise_rad_sqrt_s: 0.012,
        // The scale states learn through the accelerometer update's correlations; the bias
        // measurement in motion would take the same drift as a bias first (a constant scale
        // error on a steady turn is a bias along the turn's axis).
        motion_bias_noise_rad_per_sqrt_s: 0.0,
        // The simulated bias is small (the simulator's default sensor): a 0.5 °/s prior, as
        // these figures were measured with (1 °/s, the default, gives y within 1.4 ‰).
        bias_sigma_init_rad_per_s: 0.5f64.to_radians(),
        ..ImulabParams::default()
    }
}

#[test]
fn scale_states_estimate_a_known_scale_error() {
    for seed in [1, 2, 3] {
        let out = simulate(&config(seed, SCALE)).expect("valid config");
        let (e_off, k_off) = run(&out, &matched(0.0));
        let (e_on, k) = run(&out, &matched(0.01));
        let err = (k - SCALE) * 1e3;
        eprintln!(
            "seed {seed}: k = ({:.2}, {:.2}, {:.2}) ‰ (truth 6, −4, 5), 6D total {e_on:.3}° \
             (states off {e_off:.3}°)",
            k.x * 1e3,
            k.y * 1e3,
            k.z * 1e3
        );
        assert_eq!(k_off, Vector3::zeros(), "states off: no estimate");
        // Measured: x within 0.42 ‰, y within 0.97 ‰, z within 2.99 ‰ (z turns least about a
        // horizontal axis in this motion) over seeds 1–3.
        assert!(
            err.x.abs() < 1.5 && err.y.abs() < 1.0,
            "seed {seed}: {err:?} ‰"
        );
        assert!(err.z.abs() < 3.5, "seed {seed}: {err:?} ‰");
        for i in 0..3 {
            assert!(
                k[i] * SCALE[i] > 0.0,
                "seed {seed}: sign of axis {i}: {k:?}"
            );
        }
        // Measured 0.33–0.62 of the error without the states.
        assert!(
            e_on < 0.75 * e_off,
            "seed {seed}: {e_on:.3}° vs {e_off:.3}°"
        );
    }
}

#[test]
fn no_spurious_scale_without_a_scale_error() {
    for seed in [1, 2] {
        let out = simulate(&config(seed, Vector3::zeros())).expect("valid config");
        let (e_off, _) = run(&out, &matched(0.0));
        let (e_on, k) = run(&out, &matched(0.01));
        eprintln!(
            "seed {seed}: k = {:.3?} ‰, {e_on:.3}° vs {e_off:.3}°",
            k * 1e3
        );
        assert!(k.amax() < 2e-3, "seed {seed}: spurious scale {k:?}");
        assert!(
            e_on < 1.25 * e_off + 0.05,
            "seed {seed}: {e_on:.3}° vs {e_off:.3}°"
        );
    }
}

#[test]
fn the_states_are_off_by_default_and_the_gate_holds_the_estimate() {
    let out = simulate(&config(1, SCALE)).expect("valid config");
    // Off by default, in 6D and 9D.
    let six = ImulabParams {
        use_mag: false,
        ..ImulabParams::default()
    };
    let mut f6 = Imulab::new(six).expect("defaults are valid");
    let _ = run_filter(&mut f6, &out.samples);
    assert!(!f6.state().scale_states);
    assert_eq!(f6.state().gyro_scale_error, Vector3::zeros());
    let (e_off, _) = run(&out, &six);
    // Switched on with BROAD's gyro noise and a 2 ‰ prior they learn slowly but in the right
    // direction and do not make the error larger.
    let (e_on, k_on) = run(
        &out,
        &ImulabParams {
            gyro_scale_sigma_init: 0.002,
            ..six
        },
    );
    assert!(k_on.x > 0.0, "{k_on:?}");
    assert!(e_on <= e_off, "{e_on:.3}° vs {e_off:.3}°");
    // A closed gate: the states stay in the covariance, the accelerometer does not move the
    // estimate (only a rest update can, through the bias–scale correlation: measured 4.6e-5).
    let (_, k_gated) = run(
        &out,
        &ImulabParams {
            gyro_scale_gate_rate_rad_per_s: 1e-6,
            ..matched(0.01)
        },
    );
    assert!(k_gated.amax() < 2e-4, "{k_gated:?}");
    // 9D: never used, even when asked for.
    let mut f9 = Imulab::new(ImulabParams {
        gyro_scale_sigma_init: 0.002,
        ..ImulabParams::default()
    })
    .expect("valid parameters");
    let _ = run_filter(&mut f9, &out.samples);
    assert!(!f9.state().scale_states);
    assert_eq!(f9.state().gyro_scale_error, Vector3::zeros());
    assert!(f9.earth_from_body().w.is_finite());
}

#[test]
fn simulator_applies_the_scale_error() {
    let c = SimConfig {
        gyro_scale_error: SCALE,
        gyro_bias_rad_per_s: BIAS,
        duration_secs: 5.0,
        ..SimConfig::ideal()
    };
    let out = simulate(&c).expect("valid config");
    for (s, w) in out
        .samples
        .iter()
        .zip(&out.truth.angular_velocity_rad_per_s)
    {
        let g = s.gyro_rad_per_s.expect("gyro present");
        let want = w + w.component_mul(&SCALE) + BIAS;
        assert!((g - want).amax() < 1e-12, "{g:?} vs {want:?}");
    }
    let bad = SimConfig {
        gyro_scale_error: Vector3::new(0.0, -1.0, 0.0),
        ..SimConfig::default()
    };
    assert!(simulate(&bad).is_err());
}
