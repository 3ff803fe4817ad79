//! The gyro error model's measurements in motion ([`crate::filter::gyro_error`]): what the tilt
//! and heading corrections say about the gyro's bias, scale and cross-axis errors, integrated
//! over steps of `BIAS_STEP_SECS` and low-passed as the corrections are.

use super::attitude::consider_bias_update;
use super::lowpass::butterworth_coefficients;
use super::{DIM, Imulab};
use crate::filter::fast_math::{one_minus_exp_neg, wrap_angle};
use crate::filter::gyro_error::{ACCEL_BIAS_FIRST, GYRO_ERROR_PARAMS};
use nalgebra::{Matrix3, Vector3};

/// Second-order low-pass channels of the gyro error's tilt measurement: the two horizontal
/// rows of `R·Φ(ω̂)` (12 each) and the horizontal part of `R·ê`.
const TILT_CHANNELS: usize = 2 * GYRO_ERROR_PARAMS + 2;

/// The inputs of the gyro error measurements ([`gyro_error`](crate::filter::gyro_error)) over
/// the current step and their low-passed values: `R·Φ(ω̂)` and `R·ê` (with
/// `R = earth_from_body`, `ê` the gyro error estimate at the measured rate), their horizontal
/// rows through the accelerometer's earth-frame low-pass (same delay) and the vertical row,
/// with the heading target, through a first-order low-pass (`heading_bias_tau_secs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasLowPass {
    /// Coefficients of the second-order low-pass at the step (`b0, a1, a2` of
    /// [`EarthLowPass`](super::EarthLowPass)'s form) and the `τ` and step they are for.
    pub(super) b0: f64,
    pub(super) a1: f64,
    pub(super) a2: f64,
    pub(super) coefficient_tau_secs: f64,
    pub(super) coefficient_dt_secs: f64,
    /// Time since the last step, seconds, and what was integrated over it: the tilt corrections
    /// (earth x, y, rad; the accelerometer's, and in 9D the magnetometer's tilt evidence when on) and
    /// the rows of `R·Φ(ω̂)·dt`.
    pub(super) pending_secs: f64,
    pub(super) pending_x: [f64; 2],
    pub(super) rows: [[f64; GYRO_ERROR_PARAMS]; 3],
    /// The heading drift the heading filter's scale state explained over the step
    /// (`Σ s·ω_up·dt`), rad.
    pub(super) scale_turn_rad: f64,
    /// Second-order filter states of the tilt channels.
    pub(super) tilt_s1: [f64; TILT_CHANNELS],
    pub(super) tilt_s2: [f64; TILT_CHANNELS],
    pub(super) tilt_running: bool,
    /// The last heading offset target (drift only), rad, and whether it came after the last
    /// step.
    pub(super) target_rad: f64,
    pub(super) target_fresh: bool,
    /// First-order low-passes of the vertical row of `R·Φ(ω̂)`, of `(R·ê)_z`, of the heading
    /// target and of the scale state's drift rate.
    pub(super) up_lp: [f64; GYRO_ERROR_PARAMS],
    pub(super) up_error_lp: f64,
    pub(super) target_lp_rad: f64,
    pub(super) scale_rate_lp_rad_per_s: f64,
    pub(super) heading_running: bool,
    /// Sum of the heading (earth z) components of the attitude corrections applied to the 6D
    /// estimate, rad: they turn the heading target without being drift.
    pub(super) heading_corrections_rad: f64,
    /// `R` at the start of the current step (for the accelerometer-bias rows).
    pub(super) r_step_start: Matrix3<f64>,
    /// The largest squared rate over the current step, rad²/s².
    pub(super) step_rate_sq: f64,
    /// The motion measurement's noise estimated from its innovations.
    pub(super) motion_noise: MotionNoise,
}

impl Default for BiasLowPass {
    fn default() -> Self {
        Self {
            b0: 0.0,
            a1: 0.0,
            a2: 0.0,
            coefficient_tau_secs: 0.0,
            coefficient_dt_secs: 0.0,
            pending_secs: 0.0,
            pending_x: [0.0; 2],
            rows: [[0.0; GYRO_ERROR_PARAMS]; 3],
            scale_turn_rad: 0.0,
            tilt_s1: [0.0; TILT_CHANNELS],
            tilt_s2: [0.0; TILT_CHANNELS],
            tilt_running: false,
            target_rad: 0.0,
            target_fresh: false,
            up_lp: [0.0; GYRO_ERROR_PARAMS],
            up_error_lp: 0.0,
            target_lp_rad: 0.0,
            scale_rate_lp_rad_per_s: 0.0,
            heading_running: false,
            heading_corrections_rad: 0.0,
            r_step_start: Matrix3::identity(),
            step_rate_sq: 0.0,
            motion_noise: MotionNoise::default(),
        }
    }
}

impl BiasLowPass {
    /// One step of the second-order low-pass; `None` on the first call, which starts the
    /// filter in its steady state for `x`.
    fn tilt_step(&mut self, x: &[f64; TILT_CHANNELS]) -> Option<[f64; TILT_CHANNELS]> {
        let (b0, a1, a2) = (self.b0, self.a1, self.a2);
        if !self.tilt_running {
            for ((s1, s2), &v) in self.tilt_s1.iter_mut().zip(&mut self.tilt_s2).zip(x) {
                *s1 = v * (1.0 - b0);
                *s2 = v * (b0 - a2);
            }
            self.tilt_running = true;
            return None;
        }
        Some(std::array::from_fn(|i| {
            let y = x[i] * b0 + self.tilt_s1[i];
            self.tilt_s1[i] = x[i] * (2.0 * b0) - y * a1 + self.tilt_s2[i];
            self.tilt_s2[i] = x[i] * b0 - y * a2;
            y
        }))
    }

    /// The second-order low-pass's coefficients for delay `tau_secs` at a step of `dt_secs`
    /// (recomputed only when the step changes by more than 1 %: the response barely moves).
    fn set_coefficients(&mut self, tau_secs: f64, dt_secs: f64) {
        if tau_secs.to_bits() == self.coefficient_tau_secs.to_bits()
            && (dt_secs - self.coefficient_dt_secs).abs() <= 0.01 * dt_secs
        {
            return;
        }
        (self.b0, self.a1, self.a2) = butterworth_coefficients(tau_secs, dt_secs);
        self.coefficient_tau_secs = tau_secs;
        self.coefficient_dt_secs = dt_secs;
    }
}

/// The step of the gyro error model, seconds: its measurements are of quantities low-passed
/// with a delay of seconds (`accel_lp_tau_secs`, `heading_bias_tau_secs`), so 2.5 updates a
/// second, of the inputs integrated over each step, carry what every sample would, at a
/// fraction of the cost (a 0.2 s step was worse on BROAD's 6D, not better).
pub(super) const BIAS_STEP_SECS: f64 = 0.4;

impl Imulab {
    /// One sample's share of the gyro error measurements: the earth-frame regressor rows
    /// `R·Φ(ω̂)·dt` (see [`gyro_error`](crate::filter::gyro_error); the vertical row only for
    /// the heading's measurement), integrated over the step.
    pub(super) fn gyro_error_sample(&mut self, r_dt: &Matrix3<f64>, w: &Vector3<f64>, dt: f64) {
        let rows = if self.params.use_mag && self.params.heading_bias_noise_rad_per_sqrt_s > 0.0 {
            3
        } else {
            2
        };
        let st = &mut self.state;
        let matrix = st.gyro_error.matrix_on;
        let lp = &mut st.bias_lp;
        if lp.pending_secs == 0.0 {
            lp.r_step_start = *r_dt / dt;
            lp.step_rate_sq = 0.0;
        }
        lp.step_rate_sq = lp.step_rate_sq.max(w.norm_squared());
        for i in 0..rows {
            let row = [r_dt[(i, 0)], r_dt[(i, 1)], r_dt[(i, 2)]];
            let acc = &mut lp.rows[i];
            for k in 0..3 {
                acc[k] += row[k];
            }
            if matrix {
                for j in 0..3 {
                    for k in 0..3 {
                        acc[3 + 3 * j + k] += w[j] * row[k];
                    }
                }
            }
        }
        lp.pending_secs += dt;
    }

    /// The gyro error step: the motion measurement of the tilt corrections, the 9D heading
    /// drift's, or the rest measurement, then the bias handed to the attitude filter.
    ///
    /// Motion: the tilt correction that follows the low-passed direction turns the orientation
    /// by the low-passed drift, so `Σx/Δt = LP(R·e) − LP(R·ê)` (horizontal part) and
    /// `Σx/Δt + LP(R·ê) = LP(R·Φ)·θ` (in 9D `Σx` holds the magnetometer's tilt evidence too when
    /// `mag_tilt_drift_tau_secs` is on). Heading (9D): the heading offset target drifts at
    /// `−(R·(e − ê))_z − s·ω_up`, and its first-order low-passed rate gives
    /// `LP(r₃·ê) − rate − LP(s·ω_up) = LP(r₃·Φ)·θ`.
    #[inline(never)]
    pub(super) fn gyro_error_step(&mut self) {
        let p = self.params;
        let rest = self.state.rest;
        let st = &mut self.state;
        let lp = &mut st.bias_lp;
        let dt = std::mem::take(&mut lp.pending_secs);
        let x = std::mem::take(&mut lp.pending_x);
        let mut rows = std::mem::take(&mut lp.rows);
        // The accelerometer's bias β: the measured "up" is off by (R·β)_h/g, so the tilt the
        // correction follows, (u_y, −u_x), moves by ([ΔR]₁·β, −[ΔR]₀·β)/g over the step (ΔR
        // the change of R = earth_from_body over it). Not in fast steps, where a sensor off the
        // rotation axis feels a centripetal force fixed in the body like a bias (the rows stay
        // zero: the step tells nothing about β).
        let slow = lp.step_rate_sq < self.coefficients.scale_gate_rate_sq;
        if st.gyro_error.states == GYRO_ERROR_PARAMS && slow {
            let r_now = st.q6.to_rotation_matrix().into_inner();
            let d = r_now - lp.r_step_start;
            let g = crate::STANDARD_GRAVITY_M_PER_S2;
            for k in 0..3 {
                rows[0][ACCEL_BIAS_FIRST + k] = d[(1, k)] / g;
                rows[1][ACCEL_BIAS_FIRST + k] = -d[(0, k)] / g;
            }
        }
        let scale_turn = std::mem::take(&mut lp.scale_turn_rad);
        let target = lp.target_fresh.then_some(lp.target_rad);
        lp.target_fresh = false;
        if !(dt > 0.0 && dt.is_finite()) {
            return;
        }
        let inv_dt = dt.recip();
        let ge = &mut st.gyro_error;
        // `R·ê` over the step: `θ̂` changed only at the last step, so it is the rows times `θ̂`.
        let rate_error: [f64; 3] = std::array::from_fn(|i| {
            rows[i]
                .iter()
                .zip(&ge.theta)
                .map(|(a, b)| a * b)
                .sum::<f64>()
        });
        ge.predict(
            p.bias_walk_rad_per_s_sqrt_s.powi(2) * dt,
            p.gyro_scale_walk_per_sqrt_s.powi(2) * dt,
            p.accel_bias_walk_m_per_s2_sqrt_s.powi(2) * dt,
        );
        let (bias_clip, matrix_clip) = (p.bias_clip_rad_per_s, p.gyro_matrix_clip);
        // The tilt rows through the accelerometer's low-pass.
        lp.set_coefficients(st.accel_lp_tau_now_secs, dt);
        let mut input = [0.0; TILT_CHANNELS];
        for i in 0..2 {
            for k in 0..GYRO_ERROR_PARAMS {
                input[i * GYRO_ERROR_PARAMS + k] = rows[i][k] * inv_dt;
            }
            input[2 * GYRO_ERROR_PARAMS + i] = rate_error[i] * inv_dt;
        }
        let tilt = lp.tilt_step(&input);
        // The bias is the attitude filter's (its rest updates correct the attitude too, through
        // their correlation): start from it.
        let pbb = st.covariance.fixed_view::<3, 3>(3, 3).into_owned();
        let bias = st.bias_rad_per_s;
        ge.set_bias_with_covariance([bias.x, bias.y, bias.z], &pbb);
        let theta = ge.theta;
        let dot = |h: &[f64]| h.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>();
        let mut tilt_gain = None;
        let mut heading_gain = None;
        if !rest
            && let Some(y) = tilt
            && p.motion_bias_noise_rad_per_sqrt_s > 0.0
        {
            let mut h = [[0.0; GYRO_ERROR_PARAMS]; 2];
            let mut e = [0.0; 2];
            for i in 0..2 {
                h[i].copy_from_slice(&y[i * GYRO_ERROR_PARAMS..(i + 1) * GYRO_ERROR_PARAMS]);
                e[i] = (x[i] * inv_dt + y[2 * GYRO_ERROR_PARAMS + i] - dot(&h[i]))
                    .clamp(-bias_clip, bias_clip);
            }
            let ramp =
                (p.accel_lp_tau_secs / st.accel_lp_tau_now_secs).powf(p.accel_lp_ramp_noise_power);
            let r_model = p.motion_bias_noise_rad_per_sqrt_s.powi(2) * inv_dt * ramp;
            let r = lp.motion_noise.variance(ge, &h, &e, r_model, dt, &p);
            tilt_gain = ge
                .update::<2>(&h, &e, r, bias_clip, matrix_clip)
                .map(|gain| {
                    (
                        [[h[0][0], h[0][1], h[0][2]], [h[1][0], h[1][1], h[1][2]]],
                        gain,
                    )
                });
        }
        // The heading rows (9D) through a first-order low-pass, at a fresh reading; a step
        // without one (disturbed, missing) starts the low-pass again at the next.
        if let Some(t) = target.filter(|_| p.use_mag && p.heading_bias_noise_rad_per_sqrt_s > 0.0) {
            let row: [f64; GYRO_ERROR_PARAMS] = std::array::from_fn(|k| rows[2][k] * inv_dt);
            let re = rate_error[2] * inv_dt;
            let scale_rate = scale_turn * inv_dt;
            if lp.heading_running {
                let tau = p.heading_bias_tau_secs;
                let k = one_minus_exp_neg(dt / tau);
                let diff = wrap_angle(t - lp.target_lp_rad);
                let rate = diff / tau;
                lp.target_lp_rad = wrap_angle(lp.target_lp_rad + k * diff);
                for (l, v) in lp.up_lp.iter_mut().zip(row) {
                    *l += k * (v - *l);
                }
                lp.up_error_lp += k * (re - lp.up_error_lp);
                lp.scale_rate_lp_rad_per_s += k * (scale_rate - lp.scale_rate_lp_rad_per_s);
                if !rest {
                    // The bias only: the magnetometer's disturbances are the heading's largest
                    // errors, and the scale about the vertical is the heading filter's own.
                    let mut h = [[0.0; GYRO_ERROR_PARAMS]];
                    h[0][..3].copy_from_slice(&lp.up_lp[..3]);
                    let theta = ge.theta;
                    let hd: f64 = h[0].iter().zip(&theta).map(|(a, b)| a * b).sum();
                    let e = (lp.up_error_lp - rate - lp.scale_rate_lp_rad_per_s - hd)
                        .clamp(-bias_clip, bias_clip);
                    let r = p.heading_bias_noise_rad_per_sqrt_s.powi(2) * inv_dt;
                    heading_gain = ge
                        .update::<1>(&h, &[e], r, bias_clip, matrix_clip)
                        .map(|gain| ([[h[0][0], h[0][1], h[0][2]]], gain));
                }
            } else {
                lp.heading_running = true;
                lp.target_lp_rad = t;
                lp.up_lp = row;
                lp.up_error_lp = re;
                lp.scale_rate_lp_rad_per_s = scale_rate;
            }
        } else {
            lp.heading_running = false;
        }
        // Back to the attitude filter: the bias and its covariance, and the attitude's
        // correlation with the bias after the update of the bias alone (a "consider" update of
        // the other states: `P_xb ← P_xb − P_xb·H_bᵀ·K_bᵀ`).
        let b = ge.bias();
        st.bias_rad_per_s = Vector3::new(b[0], b[1], b[2]);
        let pb = ge.bias_covariance();
        let dim = if st.scale_states { DIM } else { 6 };
        if let Some((hb, gain)) = tilt_gain {
            consider_bias_update(&mut st.covariance, dim, &hb, &gain);
        }
        if let Some((hb, gain)) = heading_gain {
            consider_bias_update(&mut st.covariance, dim, &hb, &gain);
        }
        for (i, row) in pb.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                st.covariance[(3 + i, 3 + j)] = v;
            }
        }
    }
}

/// The motion measurement's noise variance estimated from its innovations
/// (`motion_bias_adapt_secs`): the innovations' expected power is `h·P·hᵀ + r` per axis, so
/// `e² − h·P·hᵀ`, averaged, estimates `r` (an innovation-based adaptive measurement noise,
/// Mehra 1972; Sage & Husa 1969): what the gyro's noise, its scale errors and the linear
/// acceleration the low-pass lets through put into the corrections on this recording, where
/// `motion_bias_noise_rad_per_sqrt_s` is one value for every part and motion.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct MotionNoise {
    /// The estimate, rad²/s² per axis.
    var: f64,
}

impl MotionNoise {
    /// The variance to use, rad²/s²: the model's `r_model`, or where larger the estimate
    /// (times `motion_bias_adapt_gain`), updated with this step's innovations `e` first.
    fn variance(
        &mut self,
        ge: &crate::filter::gyro_error::GyroErrorEstimate,
        h: &[[f64; GYRO_ERROR_PARAMS]; 2],
        e: &[f64; 2],
        r_model: f64,
        dt: f64,
        p: &super::ImulabParams,
    ) -> f64 {
        if p.motion_bias_adapt_secs <= 0.0 {
            return r_model;
        }
        let explained = ge.predicted_variance(&h[0]) + ge.predicted_variance(&h[1]);
        let excess = 0.5 * (e[0] * e[0] + e[1] * e[1] - explained);
        // A first-order low-pass from 0: the model's noise until the innovations have shown
        // more for a while (a running mean over the first steps instead, which carries the
        // start-up transient of the corrections for `motion_bias_adapt_secs`, made seed set 1
        // of the sweep worse).
        if excess.is_finite() {
            self.var += one_minus_exp_neg(dt / p.motion_bias_adapt_secs) * (excess - self.var);
        }
        (self.var * p.motion_bias_adapt_gain).max(r_model * p.motion_bias_adapt_floor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::gyro_error::GyroErrorEstimate;
    use crate::filter::imulab::ImulabParams;

    /// Bias rows only, one axis each (the matrix columns zero).
    fn rows() -> [[f64; GYRO_ERROR_PARAMS]; 2] {
        let mut h = [[0.0; GYRO_ERROR_PARAMS]; 2];
        h[0][0] = 1.0;
        h[1][1] = 1.0;
        h
    }

    #[test]
    fn motion_noise_is_the_models_when_off() {
        let ge = GyroErrorEstimate::new(0.01, 0.0);
        let mut n = MotionNoise::default();
        let p = ImulabParams {
            motion_bias_adapt_secs: 0.0,
            ..ImulabParams::default()
        };
        let r = n.variance(&ge, &rows(), &[1.0, -1.0], 4e-5, 0.4, &p);
        assert_eq!(r.to_bits(), 4e-5_f64.to_bits());
        assert_eq!(n, MotionNoise::default());
    }

    #[test]
    fn motion_noise_follows_the_innovations_beyond_the_prediction() {
        // P = (0.01 rad/s)² per bias axis: h·P·hᵀ = 1e-4 on each row.
        let ge = GyroErrorEstimate::new(0.01, 0.0);
        let p = ImulabParams {
            motion_bias_adapt_secs: 20.0,
            motion_bias_adapt_gain: 1.0,
            ..ImulabParams::default()
        };
        let r_model = 4e-5;
        // Innovations the prediction explains (e² = h·P·hᵀ): the model's noise stays.
        let mut n = MotionNoise::default();
        for _ in 0..500 {
            let r = n.variance(&ge, &rows(), &[0.01, 0.01], r_model, 0.4, &p);
            assert_eq!(r.to_bits(), r_model.to_bits());
        }
        // Innovations of power 1e-4 + 1e-3 per axis: the estimate approaches the excess, 1e-3,
        // with the time constant (500 steps of 0.4 s: 10 time constants).
        let e = (1.1e-3_f64).sqrt();
        let mut r = 0.0;
        for _ in 0..500 {
            r = n.variance(&ge, &rows(), &[e, -e], r_model, 0.4, &p);
        }
        assert!((r - 1e-3).abs() < 1e-7, "{r}");
        // The gain scales it.
        let half = ImulabParams {
            motion_bias_adapt_gain: 0.5,
            ..p
        };
        let r = n.variance(&ge, &rows(), &[e, -e], r_model, 0.4, &half);
        assert!((r - 5e-4).abs() < 1e-7, "{r}");
    }

    #[test]
    fn predicted_variance_is_h_p_h() {
        let mut ge = GyroErrorEstimate::new(0.02, 0.003);
        ge.covariance[0][4] = 1e-6;
        ge.covariance[4][0] = 1e-6;
        let mut h = [0.0; GYRO_ERROR_PARAMS];
        h[0] = 0.5;
        h[4] = 2.0;
        let expected = 0.25 * 4e-4 + 4.0 * 9e-6 + 2.0 * 0.5 * 2.0 * 1e-6;
        assert!((ge.predicted_variance(&h) - expected).abs() < 1e-15);
    }
}
