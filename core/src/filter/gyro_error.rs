//! The gyro's error model learnt on line: a Kalman filter over the parameters of
//! `ω_measured = ω + b + M·ω` (bias `b`, rad/s, and the matrix `M` of scale-factor errors on
//! its diagonal and cross-axis sensitivities off it, dimensionless), for imulab's filter.
//!
//! Every measurement is linear in the parameters `θ = [b, M₀₀, M₁₀, M₂₀, M₀₁, …, M₂₂]` (`M`
//! column by column): the gyro error at a rate `ω` is `Φ(ω)·θ` with
//! `Φ(ω) = [I, ω_x·I, ω_y·I, ω_z·I]` (3 × 12), so an earth-frame drift `R·(e − ê)` is
//! `R·Φ(ω)·(θ − θ̂)`. [`super::Imulab`] feeds it the drift the accelerometer's tilt correction
//! and the magnetometer's heading see, through the same low-passes as those corrections, and
//! the gyro itself at rest. With the matrix off (`matrix_sigma` 0) only the three bias states
//! are estimated (a measurement's matrix columns are then ignored).
//!
//! Three more parameters, the accelerometer's bias `β` (m/s², body frame;
//! [`GyroErrorEstimate::with_accel_bias`]), share the model: a bias moves the accelerometer's
//! "up" by `(R·β)_h/g`, and as the body turns the tilt corrections follow the change of `R`
//! times `β`, in the same measurements as the gyro's drift (their columns `ΔR/g` over a step).
//! The gyro's errors and `β` are told apart only by how the drift depends on the attitude, so
//! they are estimated together, with their correlations.

/// Number of parameters: bias (3), error matrix (9) and the accelerometer's bias (3).
pub const GYRO_ERROR_PARAMS: usize = 15;

/// Index of the first accelerometer-bias parameter.
pub const ACCEL_BIAS_FIRST: usize = 12;

/// The state of the gyro error estimate: parameters and their covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroErrorEstimate {
    /// `[b (rad/s), M column by column (dimensionless)]`.
    pub theta: [f64; GYRO_ERROR_PARAMS],
    /// Covariance of `theta` (rad²/s² for the bias block, dimensionless for `M`).
    pub covariance: [[f64; GYRO_ERROR_PARAMS]; GYRO_ERROR_PARAMS],
    /// Parameters estimated: 3 (bias), 12 (bias and matrix) or 15 (with the accelerometer's
    /// bias).
    pub states: usize,
    /// Whether the matrix is estimated (with the accelerometer's bias on, `states` is 15 either
    /// way).
    pub matrix_on: bool,
    /// Bound of the accelerometer-bias estimate, m/s².
    pub accel_clip: f64,
}

impl Default for GyroErrorEstimate {
    fn default() -> Self {
        Self::new(0.0, 0.0)
    }
}

impl GyroErrorEstimate {
    /// A zero estimate with prior sigmas `bias_sigma` (rad/s) and `matrix_sigma`
    /// (dimensionless; 0: the matrix is not estimated).
    pub fn new(bias_sigma: f64, matrix_sigma: f64) -> Self {
        let states = if matrix_sigma > 0.0 {
            GYRO_ERROR_PARAMS
        } else {
            3
        };
        let mut covariance = [[0.0; GYRO_ERROR_PARAMS]; GYRO_ERROR_PARAMS];
        for (i, row) in covariance.iter_mut().enumerate().take(states) {
            row[i] = if i < 3 {
                bias_sigma * bias_sigma
            } else {
                matrix_sigma * matrix_sigma
            };
        }
        Self {
            theta: [0.0; GYRO_ERROR_PARAMS],
            covariance,
            states,
            matrix_on: matrix_sigma > 0.0,
            accel_clip: 0.0,
        }
    }

    /// The same with the accelerometer's bias estimated too (prior sigma, m/s², and bound).
    #[must_use]
    pub fn with_accel_bias(mut self, sigma: f64, clip: f64) -> Self {
        if sigma > 0.0 {
            self.states = GYRO_ERROR_PARAMS;
            for i in ACCEL_BIAS_FIRST..GYRO_ERROR_PARAMS {
                self.covariance[i][i] = sigma * sigma;
            }
            self.accel_clip = clip;
        }
        self
    }

    /// The accelerometer-bias estimate, m/s² (zero when not estimated).
    pub fn accel_bias(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.theta[ACCEL_BIAS_FIRST + i])
    }

    /// The bias estimate, rad/s.
    pub fn bias(&self) -> [f64; 3] {
        [self.theta[0], self.theta[1], self.theta[2]]
    }

    /// The matrix part of the gyro error, `M·ω`, at a rate `w` (rad/s).
    pub fn matrix_times(&self, w: &[f64; 3]) -> [f64; 3] {
        let t = &self.theta;
        std::array::from_fn(|i| t[3 + i] * w[0] + t[6 + i] * w[1] + t[9 + i] * w[2])
    }

    /// Set the bias (e.g. from another estimate) with a new uncertainty, its correlations
    /// cleared.
    pub fn set_bias(&mut self, bias: [f64; 3], sigma: f64) {
        self.theta[..3].copy_from_slice(&bias);
        for i in 0..3 {
            for j in 0..GYRO_ERROR_PARAMS {
                self.covariance[i][j] = 0.0;
                self.covariance[j][i] = 0.0;
            }
            self.covariance[i][i] = sigma * sigma;
        }
    }

    /// Set the bias and its covariance block (from the attitude filter, which also learns it
    /// at rest), keeping its correlations with the matrix where the new block allows: they are
    /// scaled by the change of the bias sigmas.
    pub fn set_bias_with_covariance(&mut self, bias: [f64; 3], cov: &nalgebra::Matrix3<f64>) {
        for i in 0..3 {
            let old = self.covariance[i][i];
            let new = cov[(i, i)];
            let f = if old > 0.0 && new >= 0.0 {
                (new / old).sqrt()
            } else {
                0.0
            };
            for j in 3..GYRO_ERROR_PARAMS {
                self.covariance[i][j] *= f;
                self.covariance[j][i] = self.covariance[i][j];
            }
        }
        for i in 0..3 {
            for j in 0..3 {
                self.covariance[i][j] = cov[(i, j)];
            }
        }
        self.theta[..3].copy_from_slice(&bias);
    }

    /// The bias block of the covariance, rad²/s².
    pub fn bias_covariance(&self) -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|j| self.covariance[i][j]))
    }

    /// The predicted variance `h·P·hᵀ` of a measurement `y = h·θ` (its part from the
    /// parameters' uncertainty, without the measurement noise).
    pub fn predicted_variance(&self, h: &[f64; GYRO_ERROR_PARAMS]) -> f64 {
        let n = self.states.min(GYRO_ERROR_PARAMS);
        let p = &self.covariance;
        (0..n)
            .map(|i| h[i] * (0..n).map(|j| p[i][j] * h[j]).sum::<f64>())
            .sum()
    }

    /// Random-walk prediction: the bias variances grow by `bias_var`, the matrix variances by
    /// `matrix_var`.
    pub fn predict(&mut self, bias_var: f64, matrix_var: f64, accel_var: f64) {
        for i in 0..self.states {
            self.covariance[i][i] += if i < 3 {
                bias_var
            } else if i < ACCEL_BIAS_FIRST {
                if self.matrix_on { matrix_var } else { 0.0 }
            } else {
                accel_var
            };
        }
    }

    /// A Kalman update from `K` measurements `y = H·θ`, given as innovations `e = y − H·θ̂`,
    /// each of variance `r`; the bias is clipped to `±bias_clip`, the matrix to
    /// `±matrix_clip`. The gain's bias rows (3 × K), or `None` (nothing changed) for a
    /// singular or non-finite update.
    pub fn update<const K: usize>(
        &mut self,
        h: &[[f64; GYRO_ERROR_PARAMS]; K],
        e: &[f64; K],
        r: f64,
        bias_clip: f64,
        matrix_clip: f64,
    ) -> Option<[[f64; K]; 3]> {
        // Over the first `n` parameters; runs 2.5 times a second, so the loops stay loops (an
        // unrolled copy per size would cost the browser build more than it saves).
        let n = self.states.min(GYRO_ERROR_PARAMS);
        let p = &mut self.covariance;
        // g = P·Hᵀ (n × K).
        let mut g = [[0.0; K]; GYRO_ERROR_PARAMS];
        for (gi, pi) in g.iter_mut().zip(p.iter()).take(n) {
            for (gik, hk) in gi.iter_mut().zip(h) {
                *gik = pi.iter().zip(hk).take(n).map(|(a, b)| a * b).sum();
            }
        }
        // S = H·P·Hᵀ + r·I (K × K), inverted in closed form (K ≤ 3).
        let mut s = [[0.0; K]; K];
        for a in 0..K {
            for b in 0..K {
                let mut v = 0.0;
                for (j, gj) in g.iter().enumerate().take(n) {
                    v += h[a][j] * gj[b];
                }
                s[a][b] = v;
            }
            s[a][a] += r;
        }
        let si = invert(&s)?;
        // K = g·S⁻¹, θ += K·e, P −= K·gᵀ.
        let mut gain = [[0.0; K]; GYRO_ERROR_PARAMS];
        for (gni, gi) in gain.iter_mut().zip(&g).take(n) {
            for k in 0..K {
                let mut v = 0.0;
                for m in 0..K {
                    v += gi[m] * si[m][k];
                }
                gni[k] = v;
            }
        }
        let mut step = [0.0; GYRO_ERROR_PARAMS];
        for (st, gni) in step.iter_mut().zip(&gain).take(n) {
            let mut v = 0.0;
            for k in 0..K {
                v += gni[k] * e[k];
            }
            *st = v;
        }
        if !step.iter().all(|v| v.is_finite()) {
            return None;
        }
        for i in 0..n {
            for j in i..n {
                let mut d = 0.0;
                for k in 0..K {
                    d += gain[i][k] * g[j][k];
                }
                let v = p[i][j] - d;
                p[i][j] = v;
                p[j][i] = v;
            }
        }
        for (i, (t, st)) in self.theta.iter_mut().zip(step).enumerate().take(n) {
            let clip = if i < 3 {
                bias_clip
            } else if i < ACCEL_BIAS_FIRST {
                matrix_clip
            } else {
                self.accel_clip
            };
            *t = (*t + st).clamp(-clip, clip);
        }
        Some([gain[0], gain[1], gain[2]])
    }
}

/// The inverse of a 1 × 1, 2 × 2 or 3 × 3 symmetric matrix; `None` if singular or not finite.
fn invert<const K: usize>(s: &[[f64; K]; K]) -> Option<[[f64; K]; K]> {
    let mut out = [[0.0; K]; K];
    match K {
        1 => out[0][0] = s[0][0].recip(),
        2 => {
            let inv = (s[0][0] * s[1][1] - s[0][1] * s[1][0]).recip();
            out[0][0] = s[1][1] * inv;
            out[1][1] = s[0][0] * inv;
            out[0][1] = -s[0][1] * inv;
            out[1][0] = -s[1][0] * inv;
        }
        3 => {
            let c00 = s[1][1] * s[2][2] - s[1][2] * s[2][1];
            let c01 = s[1][2] * s[2][0] - s[1][0] * s[2][2];
            let c02 = s[1][0] * s[2][1] - s[1][1] * s[2][0];
            let inv = (s[0][0] * c00 + s[0][1] * c01 + s[0][2] * c02).recip();
            out[0][0] = c00 * inv;
            out[1][0] = c01 * inv;
            out[2][0] = c02 * inv;
            out[0][1] = (s[0][2] * s[2][1] - s[0][1] * s[2][2]) * inv;
            out[1][1] = (s[0][0] * s[2][2] - s[0][2] * s[2][0]) * inv;
            out[2][1] = (s[0][1] * s[2][0] - s[0][0] * s[2][1]) * inv;
            out[0][2] = (s[0][1] * s[1][2] - s[0][2] * s[1][1]) * inv;
            out[1][2] = (s[0][2] * s[1][0] - s[0][0] * s[1][2]) * inv;
            out[2][2] = (s[0][0] * s[1][1] - s[0][1] * s[1][0]) * inv;
        }
        _ => return None,
    }
    out.iter().flatten().all(|v| v.is_finite()).then_some(out)
}
