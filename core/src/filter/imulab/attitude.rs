//! The tilt and gyro-bias error-state Kalman filter of [`Imulab`] (6 states, 9 with the gyro
//! scale states): the prediction, the accelerometer's and the rest updates, and the covariance
//! steps they share.

use super::{DIM, Imulab};
use crate::filter::fast_math::{exp_map, normalized, one_minus_exp_neg};
use nalgebra::{Matrix3, SMatrix, Vector3};

/// `1/g²`, s⁴/m² (the linear-acceleration power as a tilt variance).
const INV_G_SQ: f64 = 1.0 / (crate::STANDARD_GRAVITY_M_PER_S2 * crate::STANDARD_GRAVITY_M_PER_S2);
/// Time constant of the spike clip's running mean square, seconds: long against a tap (a few
/// milliseconds), short against the start of a sustained acceleration.
const ACCEL_DEVIATION_TAU_SECS: f64 = 1.0;
/// Smallest rms the spike clip scales its bound by, m/s²: at rest the deviation is the
/// accelerometer's noise, and a bound of a few times that would clip the start of any motion.
const ACCEL_DEVIATION_FLOOR_M_PER_S2: f64 = 1.0;

impl Imulab {
    /// The attitude's prediction; returns `R·dt` (`R = earth_from_body` after the step) and the
    /// corrected rate, rad/s.
    pub(super) fn predict(&mut self, gyro: &Vector3<f64>, dt: f64) -> (Matrix3<f64>, Vector3<f64>) {
        let st = &mut self.state;
        let mut w = gyro - st.bias_rad_per_s;
        if st.gyro_error.matrix_on {
            // The gyro reads ω + b + M·ω: ω ≈ ω_m − b − M·ω_m (the bias the attitude filter's,
            // which its rest updates move between the gyro error steps).
            let e = st.gyro_error.matrix_times(&[gyro.x, gyro.y, gyro.z]);
            w -= Vector3::new(e[0], e[1], e[2]);
        }
        if st.scale_states {
            // The gyro reads (1 + k)·ω + b.
            w = w.component_div(&st.gyro_scale_error.add_scalar(1.0));
        }
        st.q6 *= exp_map(&(w * dt));
        let r_dt = if st.scale_states {
            self.propagate::<DIM>(&w, dt)
        } else {
            self.propagate::<6>(&w, dt)
        };
        (r_dt, w)
    }

    /// Covariance propagation over the first `D` error states (6: `[φ, δb]`, 9: with `δk`).
    ///
    /// `φ̇ = R·(ω̂ − ω) = −R·δb − R·diag(ω̂)·δk`, so `Φ = [[I, −G], [0, I]]` with
    /// `G = [R·dt, R·diag(ω̂)·dt]` (3 × (D − 3)). Blockwise with `P = [[A, B], [Bᵀ, C]]`:
    /// `B' = B − G·C`, `A' = A − B'·Gᵀ − G·Bᵀ + σ_g²·dt·I` (which equals
    /// `A − G·Bᵀ − B·Gᵀ + G·C·Gᵀ`), `C' = C + Q`. Only the upper triangles of A' and C' are
    /// computed and mirrored: P stays exactly symmetric.
    pub(super) fn propagate<const D: usize>(&mut self, w: &Vector3<f64>, dt: f64) -> Matrix3<f64> {
        let c = self.coefficients;
        let st = &mut self.state;
        let r = st.q6.to_rotation_matrix().into_inner() * dt;
        let mut g = [[0.0; DIM]; 3];
        for i in 0..3 {
            for j in 0..3 {
                g[i][j] = r[(i, j)];
                if D > 6 {
                    g[i][j + 3] = r[(i, j)] * w[j];
                }
            }
        }
        let p = &mut st.covariance;
        let n = D - 3;
        let mut b = [[0.0; DIM]; 3];
        let mut b2 = [[0.0; DIM]; 3];
        for i in 0..3 {
            for j in 0..n {
                b[i][j] = p[(i, j + 3)];
            }
        }
        for i in 0..3 {
            for j in 0..n {
                let mut v = b[i][j];
                for k in 0..n {
                    v -= g[i][k] * p[(k + 3, j + 3)];
                }
                b2[i][j] = v;
            }
        }
        let (qg, qb, qk) = (
            c.gyro_var_rate * dt,
            c.bias_var_rate * dt,
            c.scale_var_rate * dt,
        );
        for i in 0..3 {
            for j in i..3 {
                let mut a = p[(i, j)];
                for k in 0..n {
                    a -= b2[i][k] * g[j][k] + g[i][k] * b[j][k];
                }
                if i == j {
                    a += qg;
                }
                p[(i, j)] = a;
                p[(j, i)] = a;
            }
            for j in 0..n {
                p[(i, j + 3)] = b2[i][j];
                p[(j + 3, i)] = b2[i][j];
            }
        }
        for i in 3..6 {
            p[(i, i)] += qb;
        }
        for i in 6..D {
            p[(i, i)] += qk;
        }
        r
    }

    /// Apply an error-state correction `x̂ = [φ̂, δb̂, δk̂]` (the first `D` states).
    pub(super) fn apply<const D: usize>(&mut self, x: &[f64; DIM]) {
        let st = &mut self.state;
        let correction = exp_map(&Vector3::new(-x[0], -x[1], -x[2]));
        st.q6 = normalized((correction * st.q6).quaternion());
        st.accel_lp.rotate(&correction);
        st.bias_lp.heading_corrections_rad += x[2];
        let clip = self.params.bias_clip_rad_per_s;
        let b = &mut st.bias_rad_per_s;
        for i in 0..3 {
            b[i] = (b[i] - x[i + 3]).clamp(-clip, clip);
        }
        if D > 6 {
            let clip = self.params.gyro_scale_clip;
            let k = &mut st.gyro_scale_error;
            for i in 0..3 {
                k[i] = (k[i] - x[i + 6]).clamp(-clip, clip);
            }
        }
    }

    /// `P ← P − K·(P·Hᵀ)ᵀ` for a measurement of the states `H` selects (`N` of them, from
    /// `first`), with the gain `K` (D × N) whose rows are zero after the first `G`: the Kalman
    /// update of the covariance, a Schmidt "consider" update of the states from `G` on (their
    /// covariance with the others is updated, their own block is not). `K·(P·Hᵀ)ᵀ` is
    /// symmetric (`K = P·Hᵀ·S⁻¹`, `S` symmetric): its upper triangle is computed and mirrored,
    /// `(K·H·P)_ij = K_i·(P·Hᵀ)_j` for the gain rows `i < G`, zero between two later rows.
    /// Every bound is a constant, so the loops unroll into straight-line code.
    pub(super) fn covariance_update<const N: usize, const D: usize, const G: usize>(
        &mut self,
        k: &[[f64; N]; DIM],
        first: usize,
    ) {
        let p = &mut self.state.covariance;
        let ph: [[f64; N]; DIM] =
            std::array::from_fn(|i| std::array::from_fn(|n| p[(i, first + n)]));
        for i in 0..G {
            for j in i..D {
                let mut d = k[i][0] * ph[j][0];
                for n in 1..N {
                    d += k[i][n] * ph[j][n];
                }
                let v = p[(i, j)] - d;
                p[(i, j)] = v;
                p[(j, i)] = v;
            }
        }
    }

    /// [`Self::covariance_update`] for gain rows anywhere (`gain_rows`): a row `i` without gain
    /// takes its term from the other row, `(K·H·P)_ij = K_j·(P·Hᵀ)_i`.
    pub(super) fn covariance_update_rows<const N: usize, const D: usize>(
        &mut self,
        k: &[[f64; N]; DIM],
        first: usize,
        gain_rows: &[bool; DIM],
    ) {
        let p = &mut self.state.covariance;
        let ph: [[f64; N]; DIM] =
            std::array::from_fn(|i| std::array::from_fn(|n| p[(i, first + n)]));
        for i in 0..D {
            for j in i..D {
                let (a, b) = match (gain_rows[i], gain_rows[j]) {
                    (true, _) => (&k[i], &ph[j]),
                    (false, true) => (&k[j], &ph[i]),
                    (false, false) => continue,
                };
                let mut d = 0.0;
                for n in 0..N {
                    d += a[n] * b[n];
                }
                let v = p[(i, j)] - d;
                p[(i, j)] = v;
                p[(j, i)] = v;
            }
        }
    }

    pub(super) fn accel_update(&mut self, a: &Vector3<f64>, gyro: &Vector3<f64>, dt: f64) {
        let c = self.coefficients;
        let ab = self.state.gyro_error.accel_bias();
        let corrected = a - Vector3::new(ab[0], ab[1], ab[2]);
        let a = &corrected;
        let norm = a.norm();
        let mut a_earth = self.state.q6 * a;
        let tau = self.accel_lp_tau_now(dt);
        if self.params.accel_spike_clip_sigmas > 0.0 && self.state.accel_lp.running() {
            a_earth = self.clip_spike(a_earth, dt);
        }
        let lp = if tau > 0.0 {
            self.state.accel_lp.update(&a_earth, tau, dt)
        } else {
            a_earth
        };
        self.state.accel_lp_out_m_per_s2 = lp;
        let lp_norm_sq = lp.norm_squared();
        // Also for NaN.
        if lp_norm_sq.is_nan() || lp_norm_sq <= 1e-12 {
            return;
        }
        let mut var_density = c.accel_var_density;
        if self.params.accel_noise_linacc_secs > 0.0 && tau > 0.0 {
            // The horizontal linear acceleration the low-pass removes, and its power.
            let h = a_earth - lp;
            let st = &mut self.state;
            let k = one_minus_exp_neg(dt / tau);
            st.accel_linacc_power_m2_per_s4 +=
                k * (h.x * h.x + h.y * h.y - st.accel_linacc_power_m2_per_s4);
            var_density +=
                self.params.accel_noise_linacc_secs * st.accel_linacc_power_m2_per_s4 * INV_G_SQ;
        }
        let inv_lp_norm = lp_norm_sq.sqrt().recip();
        let dn = norm - crate::STANDARD_GRAVITY_M_PER_S2;
        let w2 = (gyro - self.state.bias_rad_per_s).norm_squared();
        let mut inflation = 1.0 + dn * dn * c.inv_norm_scale_sq + w2 * c.inv_rate_scale_sq;
        if self.state.rest {
            inflation *= self.params.accel_rest_factor;
        }
        self.state.accel_inflation = inflation;
        let r = var_density / dt * inflation;
        // Measurement z = (u_y, −u_x) = (φ_x, φ_y) + noise with u = lp/|lp|; H selects the
        // first two states, S = P[0..2, 0..2] + r·I.
        let z = [lp.y * inv_lp_norm, -lp.x * inv_lp_norm];
        let motion_bias = self.params.motion_bias_noise_rad_per_sqrt_s > 0.0;
        // One instantiation for each state count and bias role, so that the covariance step
        // knows its structure at compile time.
        let x = match (self.state.scale_states, motion_bias) {
            (true, true) => {
                let learn = w2 < c.scale_gate_rate_sq;
                self.tilt_update::<DIM, false>(z, r, learn)
            }
            (true, false) => {
                let learn = w2 < c.scale_gate_rate_sq;
                self.tilt_update::<DIM, true>(z, r, learn)
            }
            (false, true) => self.tilt_update::<6, false>(z, r, false),
            (false, false) => self.tilt_update::<6, true>(z, r, false),
        };
        if motion_bias && let Some(x) = x {
            let lp = &mut self.state.bias_lp;
            lp.pending_x[0] += x[0];
            lp.pending_x[1] += x[1];
        }
    }

    /// The spike clip (`accel_spike_clip_sigmas`): the earth-frame specific force pulled in to
    /// `c·max(rms, ACCEL_DEVIATION_FLOOR_M_PER_S2)` of the low-pass's last output, the rms
    /// that of the clipped deviations (winsorised, so a spike does not widen its own bound).
    fn clip_spike(&mut self, a_earth: Vector3<f64>, dt: f64) -> Vector3<f64> {
        let st = &mut self.state;
        let d = a_earth - st.accel_lp_out_m_per_s2;
        let d2 = d.norm_squared();
        if !st.accel_deviation_sq_m2_per_s4.is_finite() {
            st.accel_deviation_sq_m2_per_s4 = d2;
            return a_earth;
        }
        let floor = ACCEL_DEVIATION_FLOOR_M_PER_S2 * ACCEL_DEVIATION_FLOOR_M_PER_S2;
        let lim2 = self.coefficients.spike_clip_sq * st.accel_deviation_sq_m2_per_s4.max(floor);
        let (out, d2) = if d2 > lim2 {
            (st.accel_lp_out_m_per_s2 + d * (lim2 / d2).sqrt(), lim2)
        } else {
            (a_earth, d2)
        };
        // The mean square's gain, recomputed only when the step changes.
        if dt.to_bits() != st.accel_deviation_dt_secs.to_bits() {
            st.accel_deviation_dt_secs = dt;
            st.accel_deviation_gain = one_minus_exp_neg(dt / ACCEL_DEVIATION_TAU_SECS);
        }
        st.accel_deviation_sq_m2_per_s4 +=
            st.accel_deviation_gain * (d2 - st.accel_deviation_sq_m2_per_s4);
        out
    }

    /// The accelerometer's Kalman update of the first `D` states; with `learn_scale` false the
    /// scale states (6..9) get a zero gain, and with `LEARN_BIAS` false the bias states (3..6)
    /// (a Schmidt "consider" update: their covariance with the other states is still updated,
    /// their own block is not).
    pub(super) fn tilt_update<const D: usize, const LEARN_BIAS: bool>(
        &mut self,
        z: [f64; 2],
        r: f64,
        learn_scale: bool,
    ) -> Option<[f64; 3]> {
        let p = &self.state.covariance;
        let (s00, s01, s11) = (p[(0, 0)] + r, p[(0, 1)], p[(1, 1)] + r);
        let det = s00 * s11 - s01 * s01;
        // Zero or non-finite: no usable innovation covariance.
        if det.is_nan() || det == 0.0 || det.is_infinite() {
            return None;
        }
        let inv_det = det.recip();
        let (i00, i01, i11) = (s11 * inv_det, -s01 * inv_det, s00 * inv_det);
        // K = P·Hᵀ·S⁻¹ (D × 2) and x̂ = K·z.
        let gain_rows: [bool; DIM] = std::array::from_fn(|i| {
            i < D && (i < 6 || learn_scale) && (LEARN_BIAS || !(3..6).contains(&i))
        });
        let k: [[f64; 2]; DIM] = std::array::from_fn(|i| {
            if !gain_rows[i] {
                return [0.0; 2];
            }
            let (p0, p1) = (p[(i, 0)], p[(i, 1)]);
            [p0 * i00 + p1 * i01, p0 * i01 + p1 * i11]
        });
        let x: [f64; DIM] = std::array::from_fn(|i| k[i][0] * z[0] + k[i][1] * z[1]);
        // The gain rows are the first 3 (tilt), 6 (tilt and bias) or all, except when the
        // scale states learn and the bias does not.
        match (D > 6 && learn_scale, LEARN_BIAS) {
            (false, false) => self.covariance_update::<2, D, 3>(&k, 0),
            (false, true) => self.covariance_update::<2, D, 6>(&k, 0),
            (true, true) => self.covariance_update::<2, D, D>(&k, 0),
            (true, false) => self.covariance_update_rows::<2, D>(&k, 0, &gain_rows),
        }
        self.apply::<D>(&x);
        Some([x[0], x[1], x[2]])
    }

    /// A reading at rest: used as a bias measurement at once, or with `rest_commit_delay_secs`
    /// gathered into blocks, each used (as one measurement of its mean over its length) once
    /// the next block has also been completed at rest.
    pub(super) fn rest_sample(&mut self, gyro: &Vector3<f64>, dt: f64) {
        let delay = self.params.rest_commit_delay_secs;
        if delay <= 0.0 {
            self.rest_bias_update(gyro, dt);
            return;
        }
        let blocks = &mut self.state.rest_blocks;
        blocks.sum_rad += gyro * dt;
        blocks.secs += dt;
        if blocks.secs < delay {
            return;
        }
        let done = (blocks.sum_rad / blocks.secs, blocks.secs);
        let ready = blocks.complete.replace(done);
        blocks.sum_rad = Vector3::zeros();
        blocks.secs = 0.0;
        if let Some((mean, secs)) = ready {
            self.rest_bias_update(&mean, secs);
        }
    }

    pub(super) fn rest_bias_update(&mut self, gyro: &Vector3<f64>, dt: f64) {
        if self.state.scale_states {
            self.rest_bias_update_n::<DIM>(gyro, dt);
        } else {
            self.rest_bias_update_n::<6>(gyro, dt);
        }
    }

    pub(super) fn rest_bias_update_n<const D: usize>(&mut self, gyro: &Vector3<f64>, dt: f64) {
        let r = self.coefficients.rest_var_density / dt;
        let p = &self.state.covariance;
        let mut s = Matrix3::from_fn(|i, j| p[(i + 3, j + 3)]);
        for i in 0..3 {
            s[(i, i)] += r;
        }
        // A tiny `dt` makes `r` (and so `S`) overflow; its inverse is then not finite: no
        // usable measurement (found by the `filters` fuzz target: `dt` 1e-316 s at rest).
        let Some(s_inv) = s.try_inverse().filter(|m| m.iter().all(|v| v.is_finite())) else {
            return;
        };
        // Innovation: predicted δb minus measured (b_est − ω): z = b_est − ω (at rest ω = 0,
        // so the scale error does not enter).
        let z = self.state.bias_rad_per_s - gyro;
        // K = P·Hᵀ·S⁻¹ (D × 3) and x̂ = K·z.
        let k: [[f64; 3]; DIM] = std::array::from_fn(|i| {
            if i >= D {
                return [0.0; 3];
            }
            std::array::from_fn(|j| (0..3).map(|n| p[(i, n + 3)] * s_inv[(n, j)]).sum::<f64>())
        });
        let x: [f64; DIM] = std::array::from_fn(|i| (0..3).map(|n| k[i][n] * z[n]).sum::<f64>());
        self.covariance_update::<3, D, D>(&k, 3);
        self.apply::<D>(&x);
    }

    pub(super) fn rest_detect(
        &mut self,
        gyro: &Vector3<f64>,
        accel: Option<&Vector3<f64>>,
        dt: f64,
    ) {
        let p = &self.params;
        let st = &mut self.state;
        let c = &self.coefficients;
        let k = one_minus_exp_neg(dt / p.rest_filter_tau_secs);
        st.gyro_lp_rad_per_s += k * (gyro - st.gyro_lp_rad_per_s);
        // Squared norms against squared thresholds (no square roots).
        let gyro_ok = (gyro - st.gyro_lp_rad_per_s).norm_squared() < c.rest_gyro_th_sq
            && (st.gyro_lp_rad_per_s - st.bias_rad_per_s).norm_squared() < c.rest_gyro_th_sq;
        let accel_ok = accel.is_some_and(|a| {
            st.accel_lp_m_per_s2 += k * (a - st.accel_lp_m_per_s2);
            (a - st.accel_lp_m_per_s2).norm_squared() < c.rest_accel_th_sq
        });
        if gyro_ok && accel_ok {
            st.rest_secs += dt;
        } else {
            st.rest_secs = 0.0;
        }
        st.rest = st.rest_secs >= p.rest_min_secs;
    }
}

/// The attitude filter's side of an update of the bias alone (the gyro error model's, gain
/// `K_b` of its bias rows for the measurement rows `H_b` of the bias): every other state's
/// correlation with the bias becomes `P_xb − P_xb·H_bᵀ·K_bᵀ` (a "consider" update of them).
pub(super) fn consider_bias_update<const K: usize>(
    p: &mut SMatrix<f64, DIM, DIM>,
    dim: usize,
    hb: &[[f64; 3]; K],
    gain: &[[f64; K]; 3],
) {
    for i in (0..dim).filter(|i| !(3..6).contains(i)) {
        let row = [p[(i, 3)], p[(i, 4)], p[(i, 5)]];
        let ph: [f64; K] =
            std::array::from_fn(|k| row[0] * hb[k][0] + row[1] * hb[k][1] + row[2] * hb[k][2]);
        for j in 0..3 {
            let v = row[j] - (0..K).map(|k| ph[k] * gain[j][k]).sum::<f64>();
            p[(i, 3 + j)] = v;
            p[(3 + j, i)] = v;
        }
    }
}

#[cfg(test)]
mod tests;
