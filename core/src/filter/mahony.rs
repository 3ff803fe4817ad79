//! Mahony's explicit complementary filter with gyro-bias estimation.
//!
//! R. Mahony, T. Hamel, J.-M. Pflimlin, "Nonlinear Complementary Filters on the Special
//! Orthogonal Group", IEEE TAC 53(5), 2008, in the quaternion form of S. Madgwick's
//! `MahonyAHRS`. With `q = earth_from_body` (NED), unit measured directions `a` (specific force)
//! and `m` (field) in the body frame, and their estimates from the current orientation:
//!
//! ```text
//! â = q⁻¹ · (0, 0, −1)                         estimated "up" in the body frame
//! h = q · m,  b = (√(h_x² + h_y²), 0, h_z)     field reference in NED, with the measured inclination
//! ŵ = q⁻¹ · b                                  estimated field direction in the body frame
//! e = a × â + q⁻¹·[(h × b)_z / |h_h|² · ẑ]    error, rad (small-angle), body frame
//! ∫ ← ∫ + k_i · e · dt                         integral feedback (= −bias estimate)
//! ω = gyro + k_p · e + ∫
//! q ← q ⊗ exp(ω · dt)                          exact exponential-map step
//! ```
//!
//! The magnetometer term differs from the papers' plain `m × ŵ` (with `ŵ = q⁻¹·b`) in two ways,
//! both for good reasons. The plain term, `q⁻¹·(h × b)`, has for a heading error `ψ` and dip `I`
//! the earth-frame value `(cos I sin I sin ψ, cos I sin I (1 − cos ψ), −cos²I sin ψ)`: it also
//! tilts (the horizontal part), and it corrects the heading at only `k_p·cos²I` (0.15·`k_p` at
//! 67° dip). imulab keeps only the vertical part and divides it by `|h_h|² = cos²I`, giving
//! `−sin ψ` about the vertical: the magnetometer corrects the heading only, at the same rate
//! `k_p` as the tilt, never the tilt. For dips above ≈ 84° (`|h_h| < 0.1`) the heading is left to
//! the gyro. (`(h × b)_z / |h_h|² = −h_y / |h_h|`.)
//!
//! The step is split as predict-then-correct: `q⁻ = q ⊗ exp(gyro·dt)`, the error `e` is
//! evaluated at `q⁻` (the orientation at the measurement's time), then
//! `q ← q⁻ ⊗ exp((k_p·e + ∫)·dt)`. Evaluating `e` at the previous orientation instead (as
//! Madgwick's reference code does) lags by one sample's rotation.
//!
//! Parameters ([`MahonyParams`]) and state ([`MahonyState`]) are kept apart; the filter has no
//! derived coefficients beyond the parameters themselves.

use super::common::{
    MIN_HORIZONTAL_FIELD, begin_update, earth_z_in_body, gyro_bookkeeping, stale_mag,
    state_readout, unit, usable,
};
use super::fast_math::{TrackedInvSqrt, exp_map, inv_sqrt, normalized};
use super::params::{filter_params, repeated_mag_doc};
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    initial_earth_from_body,
};
use nalgebra::{UnitQuaternion, Vector3};

filter_params! {
    /// Parameters of [`Mahony`], each with unit and default.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct MahonyParams {
        /// Proportional gain `k_p`: how fast the accelerometer (and magnetometer) pull the
        /// orientation, roughly the inverse time constant of the correction. Small: smooth but
        /// slow to correct gyro drift; large: follows the accelerometer's noise and any linear
        /// acceleration. Default 1.0.
        #[param(unit = "1/s", min = 0.0, max = 100.0)]
        pub kp_per_s: f64 = 1.0,
        /// Integral gain `k_i`: how fast the gyro bias is learnt. 0 disables bias estimation;
        /// large values oscillate. Default 0.05 (bias time constant ≈ `k_p/k_i` = 20 s).
        #[param(unit = "1/s²", min = 0.0, max = 10.0)]
        pub ki_per_s2: f64 = 0.05,
        /// Largest `dt_secs` accepted, seconds (> 0); samples after a longer gap are skipped and
        /// counted. Default 1.0.
        pub max_dt_secs: f64 = 1.0,
        /// Use the magnetometer for heading when a reading is given (9D); `false` gives a 6D
        /// filter whose heading drifts freely. Default `true`.
        pub use_mag: bool = true,
        #[doc = repeated_mag_doc!()]
        pub ignore_repeated_mag: bool = true,
        /// Run the published form instead (Mahony et al. 2008 as in Madgwick's `MahonyAHRS`
        /// and the `ahrs` Python package): the error evaluated at the previous orientation, the
        /// plain magnetometer term `m × ŵ` (which also tilts, and corrects the heading at only
        /// `k_p·cos²(dip)`), and a first-order step `q ← q + ½ q ⊗ (0, ω)·dt`, normalised. For
        /// comparisons with other implementations at the same gains. Default off (imulab's
        /// form: the heading-only field term and the exact step, see the module docs).
        #[param(flag)]
        pub reference_form: bool = false,
    }
}

/// The evolving state of [`Mahony`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MahonyState {
    /// Orientation estimate, `earth_from_body`, NED.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Integral feedback term, rad/s, body frame (the negated gyro-bias estimate).
    pub integral_rad_per_s: Vector3<f64>,
    /// Whether the first usable sample has set the orientation.
    pub initialised: bool,
    /// Time of samples skipped for a non-finite gyro, seconds, added to the next good sample's
    /// `dt_secs` so that the skipped interval's rotation is not lost.
    pub pending_dt_secs: f64,
    /// The last magnetometer reading given, µT (for `ignore_repeated_mag`).
    pub last_mag_ut: Option<Vector3<f64>>,
    /// `1/|h_h|`, 1/µT: the inverse horizontal strength of the last reading used.
    pub inv_horizontal_ut: TrackedInvSqrt,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

impl Default for MahonyState {
    fn default() -> Self {
        Self {
            earth_from_body: UnitQuaternion::identity(),
            integral_rad_per_s: Vector3::zeros(),
            initialised: false,
            pending_dt_secs: 0.0,
            last_mag_ut: None,
            inv_horizontal_ut: TrackedInvSqrt::default(),
            stats: FilterStats::default(),
        }
    }
}

/// Mahony's complementary filter (see the module docs for the equations).
///
/// The first sample with a usable accelerometer initialises the orientation from accelerometer
/// and magnetometer ([`initial_earth_from_body`]); if the first sample has no accelerometer the
/// filter starts at identity and integrates the gyro.
///
/// Bad input is skipped and counted in [`FilterStats`], never a panic: a sample with a
/// non-finite gyro is dropped (its `dt_secs` is carried over to the next good sample, which is
/// integrated over both intervals); a non-finite or zero accelerometer or magnetometer reading
/// is ignored (the gyro is still used); `dt_secs` that is not finite, ≤ 0 or (with any
/// carried-over time) above `max_dt_secs` skips the sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mahony {
    params: MahonyParams,
    state: MahonyState,
}

impl Mahony {
    /// A filter with validated parameters.
    pub fn new(params: MahonyParams) -> Result<Self, FilterError> {
        let bad = |name, value: f64, reason| FilterError::InvalidParameter {
            name,
            value,
            reason,
        };
        if !(params.kp_per_s.is_finite() && params.kp_per_s >= 0.0) {
            return Err(bad("kp_per_s", params.kp_per_s, "must be finite and ≥ 0"));
        }
        if !(params.ki_per_s2.is_finite() && params.ki_per_s2 >= 0.0) {
            return Err(bad("ki_per_s2", params.ki_per_s2, "must be finite and ≥ 0"));
        }
        if !(params.max_dt_secs.is_finite() && params.max_dt_secs > 0.0) {
            return Err(bad(
                "max_dt_secs",
                params.max_dt_secs,
                "must be finite and > 0",
            ));
        }
        Ok(Self {
            params,
            state: MahonyState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &MahonyParams {
        &self.params
    }

    /// The state.
    pub fn state(&self) -> &MahonyState {
        &self.state
    }

    /// What was done with the input so far.
    pub fn stats(&self) -> FilterStats {
        self.state.stats
    }

    /// The current gyro-bias estimate, rad/s, body frame (`−integral`).
    pub fn gyro_bias_estimate_rad_per_s(&self) -> Vector3<f64> {
        -self.state.integral_rad_per_s
    }

    /// One step of the published form (`reference_form`), with unit `a` and `m`: error at
    /// the previous orientation, `e = a × â + m × ŵ` with `ŵ = q⁻¹·(|h_h|, 0, h_z)`, integral
    /// and proportional feedback only with an accelerometer reading, first-order integration.
    fn reference_step(
        &mut self,
        dt_secs: f64,
        gyro_rad_per_s: Vector3<f64>,
        a: Option<Vector3<f64>>,
        m: Option<Vector3<f64>>,
    ) {
        let st = &mut self.state;
        let q = st.earth_from_body;
        let mut omega = gyro_rad_per_s;
        if let Some(a) = a {
            let up_est = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, -1.0));
            let mut error = a.cross(&up_est);
            if let Some(m) = m {
                let h = q.transform_vector(&m);
                let b = Vector3::new((h.x * h.x + h.y * h.y).sqrt(), 0.0, h.z);
                let w_est = q.inverse_transform_vector(&b);
                let n = w_est.norm();
                if n > 0.0 {
                    error += m.cross(&(w_est / n));
                }
            }
            st.integral_rad_per_s += self.params.ki_per_s2 * dt_secs * error;
            omega += self.params.kp_per_s * error + st.integral_rad_per_s;
        }
        let qv = q.into_inner();
        let q_dot = qv * nalgebra::Quaternion::from_imag(omega) * 0.5;
        let next = qv + q_dot * dt_secs;
        let n = next.norm();
        if n.is_finite() && n > 0.0 {
            st.earth_from_body = UnitQuaternion::new_unchecked(next / n);
            st.stats.updates += 1;
        } else {
            st.stats.skipped_non_finite += 1;
        }
    }

    /// Set the orientation (e.g. from a known start), keeping the bias estimate; marks the
    /// filter initialised.
    pub fn set_earth_from_body(&mut self, earth_from_body: UnitQuaternion<f64>) {
        self.state.earth_from_body = earth_from_body;
        self.state.initialised = true;
    }
}

gyro_bookkeeping!(Mahony);

/// The unit vector of a reading kept with its squared length ([`usable`]).
fn unit_mag(m: Option<(Vector3<f64>, f64)>) -> Option<Vector3<f64>> {
    m.map(|(m, norm_sq)| m * inv_sqrt(norm_sq))
}

impl OrientationFilter for Mahony {
    fn reset(&mut self) {
        self.state = MahonyState::default();
    }

    fn feed(&mut self, input: &FilterInput) {
        let (dt_secs, gyro_rad_per_s, accel_m_per_s2, mag_ut) = input.parts();
        let Some((dt_secs, (a, m))) = begin_update(
            self,
            dt_secs,
            &gyro_rad_per_s,
            |f| {
                let st = &mut f.state;
                let a = unit(accel_m_per_s2, &mut st.stats.rejected_accel);
                // A repeated reading is stale while turning faster than ≈ 3 °/s (a 50 ms old
                // reading is then at most ≈ 0.15° off).
                let repeated = stale_mag(
                    f.params.ignore_repeated_mag,
                    &gyro_rad_per_s,
                    mag_ut,
                    &mut st.last_mag_ut,
                );
                // The reading as measured, with its squared length: the heading correction
                // below is invariant to the field's scale, so the hot path skips normalising it.
                let m = if f.params.use_mag && !repeated {
                    usable(mag_ut, &mut st.stats.rejected_mag)
                } else {
                    None
                };
                (a, m)
            },
            |f, &(a, m)| {
                f.state.initialised = true;
                a.and_then(|a| initial_earth_from_body(a, unit_mag(m)))
                    .map(|q0| f.state.earth_from_body = q0)
                    .is_some()
            },
        ) else {
            return;
        };
        if self.params.reference_form {
            self.reference_step(dt_secs, gyro_rad_per_s, a, unit_mag(m));
            return;
        }
        let st = &mut self.state;
        // Predict with the gyro first, so that the error compares this sample's measurements with
        // the orientation at this sample's time (not the previous one: that would lag by one
        // sample's rotation, ≈ 0.3° at 0.6 rad/s and 100 Hz).
        let q = st.earth_from_body * exp_map(&(gyro_rad_per_s * dt_secs));
        // The earth's z (down) in the body frame, q⁻¹·(0, 0, 1).
        let down_body = earth_z_in_body(&q);
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let mut error = Vector3::zeros();
        if let Some(a) = a {
            // a × â with the estimated up â = −down.
            error += down_body.cross(&a);
        }
        if let Some((m, norm_sq)) = m {
            // The horizontal (NED x, y) part of h = q·m, from the first two rows of q's
            // rotation matrix (h_z is not needed).
            let hx = (1.0 - 2.0 * (y * y + z * z)) * m.x
                + 2.0 * (x * y - w * z) * m.y
                + 2.0 * (x * z + w * y) * m.z;
            let hy = 2.0 * (x * y + w * z) * m.x
                + (1.0 - 2.0 * (x * x + z * z)) * m.y
                + 2.0 * (y * z - w * x) * m.z;
            let horizontal_sq = hx * hx + hy * hy;
            // Near a magnetic pole the heading is undefined: no mag correction there.
            if horizontal_sq >= MIN_HORIZONTAL_FIELD * MIN_HORIZONTAL_FIELD * norm_sq {
                // Vertical (NED z) part of ĥ × b with b = (|ĥ_h|, 0, ĥ_z), divided by |ĥ_h|²
                // (ĥ = h/|h|): −sin(heading error) = −h_y/|h_h|, about the earth's vertical,
                // expressed in the body frame (q⁻¹·(0, 0, s) = s·down).
                let inv = st.inv_horizontal_ut.next(horizontal_sq);
                error += down_body * (-hy * inv);
            }
        }
        if self.params.ki_per_s2 > 0.0 {
            st.integral_rad_per_s += self.params.ki_per_s2 * dt_secs * error;
        }
        let correction = self.params.kp_per_s * error + st.integral_rad_per_s;
        // The correction's rotation (k_p·|e|·dt, ≈ 10⁻⁴ rad a sample at the defaults) by its
        // first-order exponential (1, v/2), normalised: that turns by 2·atan(|v|/2), short of
        // |v| by |v|³/12 (10⁻¹³ rad here; a large correction, as after a long gap, is merely
        // applied a little slower).
        let half = correction * (0.5 * dt_secs);
        let q = q.quaternion() + q.quaternion() * nalgebra::Quaternion::from_imag(half);
        st.earth_from_body = normalized(&q);
        st.stats.updates += 1;
    }

    state_readout!();

    fn internals(&self) -> FilterInternals {
        FilterInternals {
            gyro_bias_rad_per_s: Some(self.gyro_bias_estimate_rad_per_s()),
            ..FilterInternals::default()
        }
    }

    fn parameters(&self) -> Vec<ParamInfo> {
        self.params.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), FilterError> {
        self.params.set(name, value)
    }
}
