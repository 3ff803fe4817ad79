//! imulab's gyro error model also learns the accelerometer's bias, from how the tilt the
//! accelerometer shows disagrees with the gyro as the body turns: checked against the
//! simulator's known bias.

use imulab_core::filter::{Imulab, ImulabParams, feed_sample};
use imulab_core::rotation::quat_from_ypr;
use imulab_core::sim::{MotionConfig, SimConfig, simulate};
use nalgebra::{Matrix3, Vector3};

/// 90 s at 100 Hz of slow continuous motion (below the 1 rad/s the error model's accelerometer
/// columns need), low noise, the given accelerometer errors.
fn config(seed: u64, bias: Vector3<f64>, scale: Vector3<f64>, cross: Matrix3<f64>) -> SimConfig {
    SimConfig {
        duration_secs: 90.0,
        seed,
        initial_earth_from_body: quat_from_ypr(0.3 * seed as f64, 0.2, -0.1),
        gyro_noise_density_rad_per_s_sqrt_hz: 0.005f64.to_radians(),
        accel_noise_density_m_per_s2_sqrt_hz: 100e-6 * 9.81,
        mag_noise_ut: 0.1,
        accel_bias_m_per_s2: bias,
        accel_scale_error: scale,
        accel_cross_axis: cross,
        motion: MotionConfig {
            amplitude_rad_per_s: 0.5,
            steady_fraction: 0.3,
            components_per_axis: 6,
            min_frequency_hz: 0.05,
            max_frequency_hz: 0.3,
            rest_periods: Vec::new(),
            ramp_secs: 0.5,
        },
        ..SimConfig::default()
    }
}

/// Run the filter with its defaults over the cell; the filter at the end.
fn run(config: &SimConfig) -> Imulab {
    let out = simulate(config).expect("valid config");
    let mut f = Imulab::new(ImulabParams::default()).expect("valid params");
    let mut prev: Option<f64> = None;
    for s in &out.samples {
        feed_sample(&mut f, s, &mut prev);
    }
    f
}

#[test]
fn learns_the_accelerometer_bias_in_motion() {
    // 5, 4 and 3 mg: about the prior's sigma (`accel_bias_sigma_init_m_per_s2`).
    let bias = Vector3::new(0.05, -0.04, 0.03);
    let mut worst: f64 = 0.0;
    for seed in 1..=3 {
        let c = config(seed, bias, Vector3::zeros(), Matrix3::zeros());
        let f = run(&c);
        let b = f.state().gyro_error.accel_bias();
        let err = (Vector3::from(b) - bias).norm();
        println!("seed {seed}: accelerometer bias {b:.4?}, error {err:.4} m/s²");
        // The bias shows only as the body's up turns, against the gyro's own errors learnt
        // alongside, with a prior of 3 mg: 90 s of slow motion take it most of the way, with
        // every axis's sign right.
        worst = worst.max(err / bias.norm());
        for k in 0..3 {
            assert!(
                b[k] * bias[k] > 0.0,
                "seed {seed}: axis {k}: {b:?} against {bias:?}"
            );
        }
    }
    assert!(worst < 0.7, "largest error {worst:.2} of the bias");
}
