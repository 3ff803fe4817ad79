//! IMU simulator with known truth.
//!
//! [`simulate`] turns a [`SimConfig`] into IMU samples ([`crate::formats::ImuSample`], SI units,
//! body frame) and the [`SimTruth`] behind them: the true orientation `earth_from_body` (NED) at
//! every sample, the true angular velocity, gyro bias, hard- and soft-iron distortion and earth
//! field. Everything is deterministic: the same config (seed included) gives the same bits on a
//! given platform (own `xoshiro256**` generator, no clock, no global state); across platforms
//! results agree to rounding (`sin`, `ln`, … of the platform's maths library may differ in the
//! last bit), which is why the app embeds a generated file rather than regenerating it.
//!
//! Truth and gyro are consistent by construction: the body turns with the constant body rate
//! `ω_k` during `(t_{k−1}, t_k]` (`ω_k` is the smooth motion evaluated at the interval's
//! midpoint), and `earth_from_body_k = earth_from_body_{k−1} ⊗ exp(ω_k·dt_k)` with the exact
//! exponential map. The noise-free, bias-free gyro of sample `k` is `ω_k`; a filter that
//! integrates sample `k`'s gyro over `dt_k = t_k − t_{k−1}` reproduces the truth exactly.
//!
//! Sensor error terms (bias random walk, cross-axis sensitivity, accelerometer bias and scale,
//! magnetometer quantisation) are documented on [`SimConfig`]; [`grades`] has sensor grades
//! from datasheets and the benchmark cells built on them.
//!
//! Conventions as in the crate docs: Hamilton quaternions, `earth_from_body * v_body = v_earth`,
//! NED earth frame, accelerometer reads specific force (+1 g up at rest).

mod config;
pub mod grades;
mod guided;
mod motion;
mod prng;
pub mod workload;

pub use config::{
    LinearAccelEpisode, MagDisturbance, MotionConfig, RestPeriod, SimConfig, demo_config,
};
pub use guided::GuidedSession;
pub use prng::Prng;

use crate::formats::ImuSample;
use motion::Motion;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use thiserror::Error;

/// The largest number of samples [`simulate`] produces (bounds memory, e.g. in the browser).
pub const MAX_SAMPLES: usize = 5_000_000;

/// Why a configuration cannot be simulated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// A parameter is not finite or out of its range.
    #[error("simulator parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// The soft-iron matrix has no inverse (the raw field would be infinite).
    #[error("soft-iron matrix is singular or not finite (determinant {determinant})")]
    SingularSoftIron {
        /// Its determinant.
        determinant: f64,
    },
    /// `duration_secs · rate_hz` asks for more than [`MAX_SAMPLES`] samples.
    #[error("{samples} samples requested, at most {max} allowed")]
    TooManySamples {
        /// Samples the config asks for.
        samples: f64,
        /// [`MAX_SAMPLES`].
        max: usize,
    },
}

/// The truth behind simulated samples. Vectors are per sample, same length as the samples.
#[derive(Clone, Debug, PartialEq)]
pub struct SimTruth {
    /// True orientation at each sample, `earth_from_body`, earth frame NED.
    pub earth_from_body: Vec<UnitQuaternion<f64>>,
    /// True body angular velocity over `(t_{k−1}, t_k]`, rad/s (what a perfect gyro reads).
    pub angular_velocity_rad_per_s: Vec<Vector3<f64>>,
    /// Gyro bias at `t = 0`, rad/s (the configured turn-on bias; constant unless the bias walks,
    /// see `gyro_bias_series_rad_per_s`).
    pub gyro_bias_rad_per_s: Vector3<f64>,
    /// Gyro bias added to each sample, rad/s, per sample: all equal to `gyro_bias_rad_per_s`
    /// without a bias random walk.
    pub gyro_bias_series_rad_per_s: Vec<Vector3<f64>>,
    /// Hard-iron offset, µT (`m_cal = soft_iron · (m_raw − hard_iron)`).
    pub hard_iron_ut: Vector3<f64>,
    /// Soft-iron matrix of the same calibration model, dimensionless.
    pub soft_iron: Matrix3<f64>,
    /// Earth field in NED, µT.
    pub field_ned_ut: Vector3<f64>,
    /// Specific force in NED, m/s², without linear-acceleration episodes (`(0, 0, −g)`).
    pub specific_force_ned_m_per_s2: Vector3<f64>,
    /// Per sample: whether a magnetic disturbance was active.
    pub mag_disturbed: Vec<bool>,
    /// Per sample: the linear acceleration of the episodes, NED, m/s² (zero outside them).
    pub linear_accel_ned_m_per_s2: Vec<Vector3<f64>>,
}

/// Simulated samples and their truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutput {
    /// The samples, SI units, body frame, every sensor present.
    pub samples: Vec<ImuSample>,
    /// The truth behind them.
    pub truth: SimTruth,
}

fn check(name: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), SimError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(SimError::InvalidParameter {
            name,
            value,
            reason,
        })
    }
}

fn check_vec(name: &'static str, v: &Vector3<f64>) -> Result<(), SimError> {
    for &x in v.iter() {
        check(name, x, true, "must be finite")?;
    }
    Ok(())
}

/// Validate a configuration; returns the sample count.
fn validate(c: &SimConfig) -> Result<usize, SimError> {
    check("rate_hz", c.rate_hz, c.rate_hz > 0.0, "must be > 0")?;
    check(
        "duration_secs",
        c.duration_secs,
        c.duration_secs >= 0.0,
        "must be ≥ 0",
    )?;
    let samples = (c.duration_secs * c.rate_hz).round();
    if samples > MAX_SAMPLES as f64 {
        return Err(SimError::TooManySamples {
            samples,
            max: MAX_SAMPLES,
        });
    }
    let m = &c.motion;
    check(
        "motion.amplitude_rad_per_s",
        m.amplitude_rad_per_s,
        m.amplitude_rad_per_s >= 0.0,
        "must be ≥ 0",
    )?;
    check(
        "motion.steady_fraction",
        m.steady_fraction,
        (0.0..=1.0).contains(&m.steady_fraction),
        "must be in [0, 1]",
    )?;
    let comps = m.components_per_axis as f64;
    check(
        "motion.components_per_axis",
        comps,
        (1..=64).contains(&m.components_per_axis),
        "must be 1–64",
    )?;
    check(
        "motion.min_frequency_hz",
        m.min_frequency_hz,
        m.min_frequency_hz > 0.0,
        "must be > 0",
    )?;
    check(
        "motion.max_frequency_hz",
        m.max_frequency_hz,
        m.max_frequency_hz >= m.min_frequency_hz,
        "must be ≥ min_frequency_hz",
    )?;
    check(
        "motion.ramp_secs",
        m.ramp_secs,
        m.ramp_secs >= 0.0,
        "must be ≥ 0",
    )?;
    for r in &m.rest_periods {
        check(
            "motion.rest_periods.start_secs",
            r.start_secs,
            true,
            "must be finite",
        )?;
        check(
            "motion.rest_periods.duration_secs",
            r.duration_secs,
            r.duration_secs >= 0.0,
            "must be ≥ 0",
        )?;
    }
    let q = c.initial_earth_from_body.quaternion();
    for &x in q.coords.iter() {
        check("initial_earth_from_body", x, true, "must be finite")?;
    }
    check_vec("gyro_bias_rad_per_s", &c.gyro_bias_rad_per_s)?;
    check_vec("gyro_scale_error", &c.gyro_scale_error)?;
    for &x in c.gyro_scale_error.iter() {
        check("gyro_scale_error", x, x > -1.0, "must be > −1")?;
    }
    check_vec("accel_bias_m_per_s2", &c.accel_bias_m_per_s2)?;
    for &x in c.accel_scale_error.iter() {
        check("accel_scale_error", x, x > -1.0, "must be > −1")?;
    }
    for &x in c.gyro_cross_axis.iter() {
        check("gyro_cross_axis", x, true, "must be finite")?;
    }
    for &x in c.accel_cross_axis.iter() {
        check("accel_cross_axis", x, true, "must be finite")?;
    }
    for (name, v) in [
        (
            "gyro_noise_density_rad_per_s_sqrt_hz",
            c.gyro_noise_density_rad_per_s_sqrt_hz,
        ),
        (
            "accel_noise_density_m_per_s2_sqrt_hz",
            c.accel_noise_density_m_per_s2_sqrt_hz,
        ),
        ("mag_noise_ut", c.mag_noise_ut),
        ("mag_quantisation_ut", c.mag_quantisation_ut),
        ("timestamp_jitter_secs", c.timestamp_jitter_secs),
        (
            "gyro_bias_walk_rad_per_s_sqrt_s",
            c.gyro_bias_walk_rad_per_s_sqrt_s,
        ),
    ] {
        check(name, v, v >= 0.0, "must be ≥ 0")?;
    }
    check(
        "gravity_m_per_s2",
        c.gravity_m_per_s2,
        c.gravity_m_per_s2 > 0.0,
        "must be > 0",
    )?;
    check(
        "field_strength_ut",
        c.field_strength_ut,
        c.field_strength_ut > 0.0,
        "must be > 0",
    )?;
    check(
        "field_inclination_rad",
        c.field_inclination_rad,
        true,
        "must be finite",
    )?;
    check(
        "field_declination_rad",
        c.field_declination_rad,
        true,
        "must be finite",
    )?;
    check_vec("hard_iron_ut", &c.hard_iron_ut)?;
    if let Some(r) = c.mag_rate_hz {
        check("mag_rate_hz", r, r > 0.0, "must be > 0")?;
    }
    for d in &c.mag_disturbances {
        check(
            "mag_disturbances.start_secs",
            d.start_secs,
            true,
            "must be finite",
        )?;
        check(
            "mag_disturbances.duration_secs",
            d.duration_secs,
            d.duration_secs >= 0.0,
            "must be ≥ 0",
        )?;
        check_vec("mag_disturbances.field_ned_ut", &d.field_ned_ut)?;
    }
    for e in &c.linear_accel_episodes {
        check(
            "linear_accel_episodes.start_secs",
            e.start_secs,
            true,
            "must be finite",
        )?;
        check(
            "linear_accel_episodes.duration_secs",
            e.duration_secs,
            e.duration_secs >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "linear_accel_episodes.amplitude_m_per_s2",
            e.amplitude_m_per_s2,
            e.amplitude_m_per_s2 >= 0.0,
            "must be ≥ 0",
        )?;
        check(
            "linear_accel_episodes.frequency_hz",
            e.frequency_hz,
            e.frequency_hz > 0.0,
            "must be > 0",
        )?;
        check_vec("linear_accel_episodes.direction_ned", &e.direction_ned)?;
    }
    Ok(samples as usize)
}

/// Simulate a recording. Deterministic in `config` (seed included); never panics.
pub fn simulate(config: &SimConfig) -> Result<SimOutput, SimError> {
    simulate_moving(config, None)
}

/// [`simulate`] with the body's angular velocity (rad/s, a function of time) given instead of
/// drawn from `config.motion` (whose rest periods and random sinusoids are then unused).
pub(crate) fn simulate_moving(
    config: &SimConfig,
    angular_velocity: Option<&dyn Fn(f64) -> Vector3<f64>>,
) -> Result<SimOutput, SimError> {
    let n = validate(config)?;
    let determinant = config.soft_iron.determinant();
    let soft_iron_inv = if determinant.is_finite() && determinant.abs() > 1e-12 {
        config.soft_iron.try_inverse()
    } else {
        None
    }
    .filter(|m| m.iter().all(|x| x.is_finite()))
    .ok_or(SimError::SingularSoftIron { determinant })?;

    // Independent streams, so switching one noise source off leaves the others unchanged.
    let mut motion_rng = Prng::stream(config.seed, 1);
    let mut gyro_rng = Prng::stream(config.seed, 2);
    let mut accel_rng = Prng::stream(config.seed, 3);
    let mut mag_rng = Prng::stream(config.seed, 4);
    let mut jitter_rng = Prng::stream(config.seed, 5);
    let mut bias_walk_rng = Prng::stream(config.seed, 6);

    let motion = Motion::new(&config.motion, &mut motion_rng);
    let rate_at = |t_secs: f64| match angular_velocity {
        Some(f) => f(t_secs),
        None => motion.angular_velocity(t_secs),
    };
    let period_secs = 1.0 / config.rate_hz;
    let jitter_secs = config.timestamp_jitter_secs.min(0.45 * period_secs);
    let gyro_sigma = config.gyro_noise_density_rad_per_s_sqrt_hz * config.rate_hz.sqrt();
    let accel_sigma = config.accel_noise_density_m_per_s2_sqrt_hz * config.rate_hz.sqrt();
    let mag_sigma = config.mag_noise_ut;
    let field_ned_ut = config.field_ned_ut();
    let specific_force_ned = config.specific_force_ned_m_per_s2();
    // The error terms are applied only when set: adding a zero vector is not bit-exact (it
    // turns −0 into +0), and the app embeds a recording of the error-free model.
    let gyro_cross = (config.gyro_cross_axis != Matrix3::zeros()).then_some(config.gyro_cross_axis);
    let accel_distorted = config.accel_bias_m_per_s2 != Vector3::zeros()
        || config.accel_scale_error != Vector3::zeros()
        || config.accel_cross_axis != Matrix3::zeros();
    let walk = config.gyro_bias_walk_rad_per_s_sqrt_s;
    let quantum_ut = config.mag_quantisation_ut;
    let noise = |rng: &mut Prng, sigma: f64| {
        if sigma == 0.0 {
            Vector3::zeros()
        } else {
            Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma
        }
    };

    let mut samples = Vec::with_capacity(n);
    let mut truth_q = Vec::with_capacity(n);
    let mut truth_w = Vec::with_capacity(n);
    let mut truth_mag_disturbed = Vec::with_capacity(n);
    let mut truth_linear = Vec::with_capacity(n);
    let mut truth_bias = Vec::with_capacity(n);
    let mut bias = config.gyro_bias_rad_per_s;
    let mut q = config.initial_earth_from_body;
    let mut prev_t = 0.0;
    let mut held_mag: Option<Vector3<f64>> = None;
    for k in 0..n {
        let t = if k == 0 {
            0.0
        } else {
            let u = if jitter_secs > 0.0 {
                jitter_rng.uniform_in(-1.0, 1.0)
            } else {
                0.0
            };
            k as f64 * period_secs + u * jitter_secs
        };
        let w = if k == 0 {
            rate_at(0.0)
        } else {
            let w = rate_at(0.5 * (prev_t + t));
            q *= UnitQuaternion::from_scaled_axis(w * (t - prev_t));
            w
        };
        // Keep |q| = 1 to rounding over long runs (renormalising is a no-op for the rotation).
        q = UnitQuaternion::new_normalize(q.into_inner());
        let body_from_earth = q.inverse();

        if k > 0 && walk > 0.0 {
            bias += noise(&mut bias_walk_rng, walk * (t - prev_t).sqrt());
        }
        let sensed_w = match gyro_cross {
            None => w + w.component_mul(&config.gyro_scale_error),
            Some(c) => w + w.component_mul(&config.gyro_scale_error) + c * w,
        };
        let gyro = sensed_w + bias + noise(&mut gyro_rng, gyro_sigma);
        let linear: Vector3<f64> = config
            .linear_accel_episodes
            .iter()
            .map(|e| e.accel_ned_m_per_s2(t))
            .sum();
        let f_body = body_from_earth * (specific_force_ned + linear);
        let sensed_f = if accel_distorted {
            f_body
                + f_body.component_mul(&config.accel_scale_error)
                + config.accel_cross_axis * f_body
                + config.accel_bias_m_per_s2
        } else {
            f_body
        };
        let accel = sensed_f + noise(&mut accel_rng, accel_sigma);
        let disturbance: Vector3<f64> = config
            .mag_disturbances
            .iter()
            .filter(|d| d.contains(t))
            .map(|d| d.field_ned_ut)
            .sum();
        let disturbed = config.mag_disturbances.iter().any(|d| d.contains(t));
        let new_mag = match config.mag_rate_hz {
            None => true,
            Some(r) => k == 0 || (t * r).floor() > (prev_t * r).floor(),
        };
        if new_mag || held_mag.is_none() {
            let m_body = body_from_earth * (field_ned_ut + disturbance);
            let raw = soft_iron_inv * m_body + config.hard_iron_ut + noise(&mut mag_rng, mag_sigma);
            held_mag = Some(if quantum_ut > 0.0 {
                raw.map(|x| (x / quantum_ut).round() * quantum_ut)
            } else {
                raw
            });
        }
        samples.push(ImuSample {
            time_secs: t,
            gyro_rad_per_s: Some(gyro),
            accel_m_per_s2: Some(accel),
            mag_ut: held_mag,
        });
        truth_q.push(q);
        truth_w.push(w);
        truth_mag_disturbed.push(disturbed);
        truth_linear.push(linear);
        truth_bias.push(bias);
        prev_t = t;
    }
    Ok(SimOutput {
        samples,
        truth: SimTruth {
            earth_from_body: truth_q,
            angular_velocity_rad_per_s: truth_w,
            gyro_bias_rad_per_s: config.gyro_bias_rad_per_s,
            gyro_bias_series_rad_per_s: truth_bias,
            hard_iron_ut: config.hard_iron_ut,
            soft_iron: config.soft_iron,
            field_ned_ut,
            specific_force_ned_m_per_s2: specific_force_ned,
            mag_disturbed: truth_mag_disturbed,
            linear_accel_ned_m_per_s2: truth_linear,
        },
    })
}
