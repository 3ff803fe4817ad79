//! Guided sessions built turn by turn, with known turns and gyro errors, for the tests of what
//! the turns observe of the gyro scales (core's `observed_turns` and the fit's refusal of an
//! axis, and the app's turn bars; included with `#[path]`).

#![allow(dead_code)]

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::calibration::imu::plan;
use imulab_core::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::{PI, TAU};

/// The sample rate, Hz.
pub const RATE_HZ: f64 = 100.0;

/// One part of a session.
#[derive(Clone, Copy, Debug)]
pub enum Step {
    /// A turn about a body axis (unit) by an angle, degrees, over a time, s, the rate a raised
    /// cosine.
    Turn(Vector3<f64>, f64, f64),
    /// Held still, s.
    Hold(f64),
}

/// The gyro's errors: it reads `scale ⊙ ω + bias + drift·t` plus white noise.
#[derive(Clone, Copy, Debug)]
pub struct GyroErrors {
    /// Per-axis scale (1 is none).
    pub scale: Vector3<f64>,
    /// Bias at the start, rad/s.
    pub bias_rad_per_s: Vector3<f64>,
    /// How fast the bias drifts (a part warming up), rad/s per s.
    pub drift_rad_per_s2: Vector3<f64>,
    /// Standard deviation of the gyro's white noise per sample, rad/s.
    pub noise_rad_per_s: f64,
}

impl GyroErrors {
    /// A consumer gyro's: scales 2–3 % off, biases of about 1 °/s, noise of 0.17 °/s a sample.
    pub fn consumer() -> Self {
        Self {
            scale: Vector3::new(1.02, 0.98, 1.03),
            bias_rad_per_s: Vector3::new(0.01, -0.02, 0.015),
            drift_rad_per_s2: Vector3::zeros(),
            noise_rad_per_s: 0.003,
        }
    }
}

/// The attitude the sessions start in: flat, z up (`earth_from_body`, NED).
pub fn start_attitude() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI)
}

/// The body axis that points up in `earth_from_body`.
fn up_body(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.inverse_transform_vector(&-Vector3::z())
}

/// The readings of 3 s held still in [`start_attitude`], then `steps`, with the gyro's
/// `errors` and an accelerometer of noise 0.012 m/s² a sample (uniform noise, a fixed PRNG).
pub fn session(steps: &[Step], errors: &GyroErrors) -> Vec<ImuSample> {
    let mut q = start_attitude();
    let mut out = Vec::new();
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    // Uniform, unit variance.
    let mut noise = move || {
        let mut one = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
        };
        Vector3::new(one(), one(), one())
    };
    let mut push = |q: &UnitQuaternion<f64>, w: Vector3<f64>, out: &mut Vec<ImuSample>| {
        let t = out.len() as f64 / RATE_HZ;
        let gyro = errors.scale.component_mul(&w)
            + errors.bias_rad_per_s
            + errors.drift_rad_per_s2 * t
            + noise() * errors.noise_rad_per_s;
        let accel = up_body(q) * STANDARD_GRAVITY_M_PER_S2 + noise() * 0.012;
        out.push(ImuSample {
            time_secs: t,
            gyro_rad_per_s: Some(gyro),
            accel_m_per_s2: Some(accel),
            mag_ut: None,
        });
    };
    for step in std::iter::once(Step::Hold(3.0)).chain(steps.iter().copied()) {
        match step {
            Step::Hold(secs) => {
                for _ in 0..(secs * RATE_HZ).round() as usize {
                    push(&q, Vector3::zeros(), &mut out);
                }
            }
            Step::Turn(axis, deg, secs) => {
                let n = (secs * RATE_HZ).round() as usize;
                for k in 0..n {
                    let s = (k as f64 + 0.5) / n as f64;
                    let w = axis * deg.to_radians() * (1.0 - (TAU * s).cos()) / secs;
                    q *= UnitQuaternion::from_scaled_axis(w / RATE_HZ);
                    push(&q, w, &mut out);
                }
            }
        }
    }
    out
}

/// Two turns, each about a body axis by an angle, rad.
type TwoTurns = [(Vector3<f64>, f64); 2];

/// The pose plan's eleven moves from its first attitude (z up), each held `hold_secs`, each
/// reached by a turn about the body's x axis and one about its y axis (the smaller pair of
/// either order): every attitude the page asks for, and never a turn about z.
pub fn plan_by_x_and_y_turns(hold_secs: f64) -> Vec<Step> {
    let mut q = start_attitude();
    let mut steps = Vec::new();
    for i in 1..plan::POSES {
        let target = plan::target_up(i);
        // (the sum of the two angles, the two turns)
        let mut best: Option<(f64, TwoTurns)> = None;
        for (first, second) in [(Vector3::x(), Vector3::y()), (Vector3::y(), Vector3::x())] {
            for a in first_angles(&up_body(&q), &target, &first) {
                let qa = q * UnitQuaternion::from_scaled_axis(first * a);
                let v = up_body(&qa);
                // The second turn, about `second`, takes v to the target within the plane
                // normal to `second`.
                let along = |u: &Vector3<f64>| u - second * second.dot(u);
                let (from, to) = (along(&v), along(&target));
                let b = from.cross(&to).dot(&second).atan2(from.dot(&to));
                for b in [b, -b] {
                    let qb = qa * UnitQuaternion::from_scaled_axis(second * b);
                    let cost = a.abs() + b.abs();
                    if (up_body(&qb) - target).norm() < 1e-9
                        && best.as_ref().is_none_or(|(c, _)| cost < *c)
                    {
                        best = Some((cost, [(first, a), (second, b)]));
                    }
                }
            }
        }
        let (_, turns) = best.unwrap_or_else(|| panic!("target {i} reached by x and y turns"));
        for (axis, angle) in turns {
            if angle.abs() > 1e-9 {
                steps.push(Step::Turn(axis, angle.to_degrees(), 1.5));
                q *= UnitQuaternion::from_scaled_axis(axis * angle);
            }
        }
        steps.push(Step::Hold(hold_secs));
    }
    steps
}

/// The angles of a turn about `axis` after which the body's up `u` has the component along the
/// other turn's axis that `target` has (both solutions of `r·cos(a − φ) = c`).
fn first_angles(u: &Vector3<f64>, target: &Vector3<f64>, axis: &Vector3<f64>) -> Vec<f64> {
    // Turning the body by `a` about `axis` turns its up by −a about it.
    let other = if axis.x.abs() > 0.5 {
        Vector3::y()
    } else {
        Vector3::x()
    };
    let third = axis.cross(&other);
    // u's component along `other` after the turn: p·cos a + q·sin a.
    let (p, q) = (u.dot(&other), u.dot(&third));
    let (r, phi) = (p.hypot(q), q.atan2(p));
    let c = target.dot(&other);
    if r < 1e-12 || c.abs() > r {
        return Vec::new();
    }
    let d = (c / r).clamp(-1.0, 1.0).acos();
    [phi + d, phi - d]
        .into_iter()
        .map(|a| (a + PI).rem_euclid(TAU) - PI)
        .collect()
}
