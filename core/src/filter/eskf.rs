//! Error-state (indirect) Kalman filter with gyro-bias states, 6D (accelerometer + gyro) and 9D
//! (+ magnetometer), modelled on NXP's accel+gyro and accel+gyro+mag Kalman filters (NXP
//! Sensor Fusion Library, "Sensor Fusion Kalman Filters", AN5023; the error-state formulation
//! of J. Solà, "Quaternion kinematics for the error-state Kalman filter", 2017, §7).
//!
//! Nominal state: `q = earth_from_body` (NED) and the gyro bias `b` (rad/s, body). Error state
//! `δx = (δθ, δb)` (6): the true orientation is `q ⊗ exp(δθ)` (δθ in the body frame, rad), the
//! true bias `b + δb`; `P` is its 6×6 covariance. Per sample, with `ω = gyro − b`:
//!
//! ```text
//! predict   q ← q ⊗ exp(ω·dt)
//!           F = [[exp(−[ω·dt]×), −I·dt], [0, I]]
//!           P ← F P Fᵀ + diag(σ_g²·dt·I, σ_w²·dt·I)
//! accel     z = a/|a|, ẑ = q⁻¹·(0, 0, −1) (up), y = z − ẑ, H = [[ẑ]×, 0]
//!           R = (σ_a²/dt)·(1 + ((|a|/g − 1)/ε)²)·I       inflated under linear acceleration
//! mag (9D)  h = q·m/|m| (NED), y = −atan2(h_y, h_x) (heading error), H = [(q⁻¹·ẑ_NED)ᵀ, 0]
//!           R = σ_m²/dt / (h_x² + h_y²)                   a heading measurement: never tilts
//! update    S = H P Hᵀ + R, K = P Hᵀ S⁻¹, d = √(yᵀ S⁻¹ y); beyond the gate γ: K ← K·γ/d
//!           δx = K y, P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ (Joseph form, symmetrised)
//! inject    q ← q ⊗ exp(δθ), b ← b + δb, δx ← 0
//! ```
//!
//! The noises are densities, so the filter behaves the same at any sample rate: the steady
//! tilt correction bandwidth is about `σ_g/σ_a` (1/s), the heading's `σ_g/σ_m`. Like NXP's
//! filters, the magnetometer enters only through the heading (the field's inclination is not
//! assumed, and a distorted field cannot tilt the estimate); unlike NXP's there is no
//! linear-acceleration or magnetic-disturbance state: linear acceleration is handled by
//! inflating the accelerometer's noise with `| |a|/g − 1 |`, and both disturbances by the
//! innovation gate (Huber weighting: an outlying measurement moves the estimate only as far
//! as one at the gate would); they are not detected as such (imulab's own filter does that).
//!
//! Parameters ([`EskfParams`]), state ([`EskfState`]) and the derived per-sample noise
//! variances are kept apart.

use super::common::{
    MIN_HORIZONTAL_FIELD, UP_NED, begin_update, gyro_bookkeeping, state_readout, unit_readings,
};
use super::fast_math::scaled_axis;
use super::params::{filter_params, repeated_mag_doc};
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    initial_earth_from_body,
};
use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, UnitQuaternion, Vector3, Vector6};
use std::ops::AddAssign as _;

filter_params! {
    /// Parameters of [`Eskf`], each with unit and default.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct EskfParams {
        /// Gyro white-noise density `σ_g`: how fast the orientation uncertainty grows between
        /// corrections. Larger: the accelerometer and magnetometer are trusted more (faster,
        /// noisier); smaller: smoother, slower to correct. Default 0.005.
        #[param(unit = "rad/s/√Hz", min = 1e-6, max = 1.0)]
        pub gyro_noise_rad_per_s_sqrt_hz: f64 = 0.005,
        /// Gyro-bias random walk `σ_w`: how fast the bias may change. 0: a constant bias (its
        /// uncertainty only shrinks); larger: tracks a drifting bias, noisier estimate.
        /// Default 1e-4.
        #[param(unit = "rad/s/√s", min = 0.0, max = 0.1)]
        pub bias_walk_rad_per_s_sqrt_s: f64 = 1e-4,
        /// Accelerometer direction noise density `σ_a`: how much a gravity reading is trusted.
        /// Larger: slower, more robust tilt correction; smaller: faster, follows linear
        /// acceleration. Default 0.05 (chosen on BROAD, see `benches/fusion/`: 0.01 follows
        /// linear accelerations).
        #[param(unit = "rad/√Hz", min = 1e-5, max = 10.0)]
        pub accel_noise_rad_sqrt_s: f64 = 0.05,
        /// Linear-acceleration tolerance `ε`, a fraction of g: the accelerometer's noise is
        /// multiplied by `1 + ((|a|/g − 1)/ε)²`, so a reading whose norm is `ε` away from 1 g
        /// counts half and readings further off barely count. Small: strict (little correction
        /// during motion, the gyro's errors then accumulate); large: accelerations tilt the
        /// estimate. Default 1.0 (on BROAD's fast trials 0.05 left the filter on the gyro alone
        /// for too long).
        #[param(unit = "g", min = 1e-3, max = 10.0)]
        pub accel_tolerance: f64 = 1.0,
        /// Magnetometer heading noise density `σ_m` for a horizontal field (divided by
        /// `cos(dip)`). Larger: slower, more robust heading correction. Default 0.05.
        #[param(unit = "rad/√Hz", min = 1e-5, max = 10.0)]
        pub mag_noise_rad_sqrt_s: f64 = 0.05,
        /// Initial gyro-bias uncertainty, used at the start and after `reset` (a change applies
        /// at the next reset). 0: the bias is assumed 0 and is learnt only through `σ_w`;
        /// larger: the bias is learnt faster at the start. Default 0.02 (≈ 1.1 °/s).
        #[param(unit = "rad/s", min = 0.0, max = 1.0)]
        pub initial_bias_sigma_rad_per_s: f64 = 0.02,
        /// The magnetometer corrects the heading when a reading is given (9D); off: 6D, the
        /// heading drifts. Default on.
        #[param(flag)]
        pub use_mag: bool = true,
        #[param(max_dt)]
        pub max_dt_secs: f64 = 1.0,
        #[doc = repeated_mag_doc!()]
        #[param(flag)]
        pub ignore_repeated_mag: bool = true,
        /// Innovation gate `γ`, in standard deviations: a measurement whose innovation is
        /// further than `γ` (Mahalanobis distance) from the prediction is weighted down (Huber)
        /// so that it moves the estimate no more than one at `γ` would, which bounds the effect
        /// of linear accelerations and magnetic disturbances. 0 disables the gate (the plain
        /// Kalman update). Default 3.
        #[param(unit = "σ", min = 0.0, max = 100.0)]
        pub gate_sigmas: f64 = 3.0,
        /// Largest heading standard deviation kept in the covariance in 6D; in 9D the larger
        /// of this and the initial 0.1 rad. Nothing observes the heading without the
        /// magnetometer; left to grow, its variance leaks into the tilt and walks the vertical
        /// gyro bias away (see `cap_heading_variance`). Default 0.03 (BROAD 6D, mean total
        /// RMSE: no cap 42.1°, 0.3 → 26.7°, 0.1 → 12.9°, 0.03 → 7.9°, 0.01 → 8.4°); 10
        /// switches the cap off.
        #[param(unit = "rad", min = 1e-3, max = 10.0)]
        pub max_heading_sigma_rad: f64 = 0.03,
    }
}

/// Initial orientation uncertainty after the accelerometer/magnetometer start, rad.
const INITIAL_ANGLE_SIGMA_RAD: f64 = 0.1;

/// The evolving state of [`Eskf`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EskfState {
    /// Orientation estimate, `earth_from_body`, NED.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Gyro-bias estimate, rad/s, body frame (subtracted from the gyro).
    pub gyro_bias_rad_per_s: Vector3<f64>,
    /// Covariance of the error state `(δθ, δb)`: rad² and (rad/s)².
    pub covariance: Matrix6<f64>,
    /// Whether the first usable sample has set the orientation.
    pub initialised: bool,
    /// Time of samples skipped for a non-finite gyro, seconds, added to the next good sample.
    pub pending_dt_secs: f64,
    /// The last magnetometer reading given, µT (for `ignore_repeated_mag`).
    pub last_mag_ut: Option<Vector3<f64>>,
    /// `| |a|/g − 1 |` of the last accelerometer reading (0 before one).
    pub accel_deviation: f64,
    /// Mahalanobis distance of the last measurement's innovation, standard deviations.
    pub last_innovation_sigmas: f64,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

impl EskfState {
    fn new(params: &EskfParams) -> Self {
        let mut covariance = Matrix6::zeros();
        let sa = INITIAL_ANGLE_SIGMA_RAD * INITIAL_ANGLE_SIGMA_RAD;
        let sb = params.initial_bias_sigma_rad_per_s * params.initial_bias_sigma_rad_per_s;
        for i in 0..3 {
            covariance[(i, i)] = sa;
            covariance[(i + 3, i + 3)] = sb;
        }
        Self {
            earth_from_body: UnitQuaternion::identity(),
            gyro_bias_rad_per_s: Vector3::zeros(),
            covariance,
            initialised: false,
            pending_dt_secs: 0.0,
            last_mag_ut: None,
            accel_deviation: 0.0,
            last_innovation_sigmas: 0.0,
            stats: FilterStats::default(),
        }
    }
}

/// The error-state Kalman filter (see the module docs).
///
/// The first sample with a usable accelerometer initialises the orientation
/// ([`initial_earth_from_body`]); without one the filter starts at identity. Bad input is
/// skipped and counted as in [`super::Mahony`]; an update that would make the state or the
/// covariance non-finite is dropped and counted as `skipped_non_finite`. Never a panic.
#[derive(Clone, Debug, PartialEq)]
pub struct Eskf {
    params: EskfParams,
    state: EskfState,
}

impl Default for Eskf {
    fn default() -> Self {
        let params = EskfParams::default();
        Self {
            state: EskfState::new(&params),
            params,
        }
    }
}

/// Keep the heading variance (along `vertical`, the earth's vertical in body axes, unit) at most
/// `max_sigma`² ([`EskfParams::max_heading_sigma_rad`]): `P ← T P Tᵀ` with
/// `T = I + (s − 1)·v vᵀ` on the attitude block, which scales the heading's row and column by
/// `s` (its correlations unchanged) and leaves every other direction alone.
///
/// Without the magnetometer (6D, or 9D without usable readings) nothing observes the heading,
/// and its variance grows without bound — with an unknown bias about the vertical, as
/// `σ_b²·t²`: radians after a minute. The covariance is linearised at the estimate, so a tilt
/// error of ε lets a fraction ε of that huge variance leak into the tilt directions; each
/// accelerometer update then "corrects" the leak through the strong heading–bias correlation and
/// walks the vertical gyro bias (and with it the heading) away, most on BROAD's slow-translation
/// trials (the body barely turns, so nothing pulls the bias back; BROAD's 6D mean uncapped:
/// BENCHMARKS.md "How the filter defaults were chosen", the ESKF's row). Capped, the leak stays
/// small; in 9D the cap (≥ the initial 0.1 rad) is far above what a magnetometer update needs
/// to take over after a gap.
fn cap_heading_variance(p: &mut Matrix6<f64>, vertical: &Vector3<f64>, max_sigma: f64) {
    let paa = p.fixed_view::<3, 3>(0, 0);
    let variance = (vertical.transpose() * paa * vertical)[(0, 0)];
    let cap = max_sigma * max_sigma;
    if variance > cap {
        let s = (cap / variance).sqrt();
        let mut t = Matrix6::identity();
        t.fixed_view_mut::<3, 3>(0, 0)
            .add_assign(vertical * vertical.transpose() * (s - 1.0));
        *p = t * *p * t.transpose();
    }
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

impl Eskf {
    /// A filter with validated parameters.
    pub fn new(params: EskfParams) -> Result<Self, FilterError> {
        params.check()?;
        Ok(Self {
            state: EskfState::new(&params),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &EskfParams {
        &self.params
    }

    /// The state.
    pub fn state(&self) -> &EskfState {
        &self.state
    }

    /// The gyro-bias estimate, rad/s, body frame.
    pub fn gyro_bias_estimate_rad_per_s(&self) -> Vector3<f64> {
        self.state.gyro_bias_rad_per_s
    }

    /// Standard deviations of the heading and tilt errors, rad (from the covariance).
    fn heading_tilt_sigma_rad(&self) -> (f64, f64) {
        let p = self.state.covariance.fixed_view::<3, 3>(0, 0);
        let vertical = self
            .state
            .earth_from_body
            .inverse_transform_vector(&Vector3::z());
        let heading = (vertical.transpose() * p * vertical)[(0, 0)].max(0.0);
        let tilt = (p.trace() - heading).max(0.0);
        (heading.sqrt(), (tilt / 2.0).sqrt())
    }

    /// A Kalman update with `N` measurements; dropped (and counted) if anything is non-finite.
    fn correct<const N: usize>(
        &mut self,
        innovation: &SMatrix<f64, N, 1>,
        h: &SMatrix<f64, N, 6>,
        noise_variance: f64,
    ) {
        let st = &mut self.state;
        let p = &st.covariance;
        let pht = p * h.transpose();
        let s = h * pht + SMatrix::<f64, N, N>::identity() * noise_variance;
        let Some(s_inv) = s.try_inverse() else {
            st.stats.skipped_non_finite += 1;
            return;
        };
        let mut k = pht * s_inv;
        // Huber weighting: an innovation beyond `gate` standard deviations (Mahalanobis) moves
        // the state only as far as one at the gate would; the covariance update (Joseph form,
        // right for any gain) then shrinks less.
        let gate = self.params.gate_sigmas;
        let mahalanobis_sq = (innovation.transpose() * s_inv * innovation)[(0, 0)];
        st.last_innovation_sigmas = mahalanobis_sq.max(0.0).sqrt();
        if gate > 0.0 && mahalanobis_sq > gate * gate {
            k *= gate / mahalanobis_sq.sqrt();
        }
        let dx: Vector6<f64> = k * innovation;
        let i_kh = Matrix6::identity() - k * h;
        let p_new = i_kh * p * i_kh.transpose() + k * k.transpose() * noise_variance;
        let p_new = (p_new + p_new.transpose()) * 0.5;
        if !(dx.iter().all(|x| x.is_finite()) && p_new.iter().all(|x| x.is_finite())) {
            st.stats.skipped_non_finite += 1;
            return;
        }
        let dtheta = Vector3::new(dx[0], dx[1], dx[2]);
        st.earth_from_body = UnitQuaternion::new_normalize(
            (st.earth_from_body * UnitQuaternion::from_scaled_axis(dtheta)).into_inner(),
        );
        st.gyro_bias_rad_per_s += Vector3::new(dx[3], dx[4], dx[5]);
        st.covariance = p_new;
    }
}

gyro_bookkeeping!(Eskf);

impl OrientationFilter for Eskf {
    fn reset(&mut self) {
        self.state = EskfState::new(&self.params);
    }

    fn feed(&mut self, input: &FilterInput) {
        let (dt_secs, gyro_rad_per_s, accel_m_per_s2, mag_ut) = input.parts();
        let Some((dt_secs, (accel_norm, a, m))) = begin_update(
            self,
            dt_secs,
            &gyro_rad_per_s,
            |f| {
                let st = &mut f.state;
                // The norm before the reading is normalised (the same square root).
                let accel_norm = accel_m_per_s2.map_or(0.0, |a| a.norm());
                let (a, m) = unit_readings(
                    accel_m_per_s2,
                    mag_ut,
                    &gyro_rad_per_s,
                    (f.params.use_mag, f.params.ignore_repeated_mag),
                    &mut st.last_mag_ut,
                    &mut st.stats,
                );
                (accel_norm, a, m)
            },
            |f, &(_, a, m)| {
                f.state.initialised = true;
                a.and_then(|a| initial_earth_from_body(a, m))
                    .map(|q0| f.state.earth_from_body = q0)
                    .is_some()
            },
        ) else {
            return;
        };
        let params = self.params;
        let st = &mut self.state;

        // Predict.
        let omega = gyro_rad_per_s - st.gyro_bias_rad_per_s;
        let step = omega * dt_secs;
        st.earth_from_body =
            UnitQuaternion::new_normalize((st.earth_from_body * scaled_axis(step)).into_inner());
        let rot_t = if step.norm_squared().is_finite() {
            Rotation3::from_scaled_axis(-step).into_inner()
        } else {
            scaled_axis(-step).to_rotation_matrix().into_inner()
        };
        let p = st.covariance;
        // F P Fᵀ with F = [[A, −I·dt], [0, I]], by blocks (A = exp(−[ω dt]×)).
        let paa = p.fixed_view::<3, 3>(0, 0).into_owned();
        let pab = p.fixed_view::<3, 3>(0, 3).into_owned();
        let pbb = p.fixed_view::<3, 3>(3, 3).into_owned();
        let top = rot_t * pab - pbb * dt_secs; // (F P)_ab = A P_ab − dt P_bb
        let new_aa = rot_t * paa * rot_t.transpose()
            - (rot_t * pab + (rot_t * pab).transpose()) * dt_secs
            + pbb * (dt_secs * dt_secs)
            + Matrix3::identity()
                * (params.gyro_noise_rad_per_s_sqrt_hz
                    * params.gyro_noise_rad_per_s_sqrt_hz
                    * dt_secs);
        let new_bb = pbb
            + Matrix3::identity()
                * (params.bias_walk_rad_per_s_sqrt_s * params.bias_walk_rad_per_s_sqrt_s * dt_secs);
        let mut p = Matrix6::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&new_aa);
        p.fixed_view_mut::<3, 3>(0, 3).copy_from(&top);
        p.fixed_view_mut::<3, 3>(3, 0).copy_from(&top.transpose());
        p.fixed_view_mut::<3, 3>(3, 3).copy_from(&new_bb);
        let vertical = st.earth_from_body.inverse_transform_vector(&Vector3::z());
        // 6D: the chosen cap; 9D: the initial uncertainty (reached only while no usable
        // magnetometer reading arrives, so BROAD's 9D results are those of the uncapped filter).
        let max_heading_sigma = if params.use_mag {
            INITIAL_ANGLE_SIGMA_RAD.max(params.max_heading_sigma_rad)
        } else {
            params.max_heading_sigma_rad
        };
        cap_heading_variance(&mut p, &vertical, max_heading_sigma);
        st.covariance = p;

        // Accelerometer: the direction of "up".
        if let Some(a) = a {
            let deviation = (accel_norm / crate::STANDARD_GRAVITY_M_PER_S2 - 1.0).abs();
            st.accel_deviation = deviation;
            let up_est = st.earth_from_body.inverse_transform_vector(&UP_NED);
            let innovation = a - up_est;
            let mut h = SMatrix::<f64, 3, 6>::zeros();
            h.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&up_est));
            let ratio = deviation / params.accel_tolerance;
            let variance = params.accel_noise_rad_sqrt_s * params.accel_noise_rad_sqrt_s / dt_secs
                * (1.0 + ratio * ratio);
            self.correct(&innovation, &h, variance);
        }

        // Magnetometer: the heading only.
        if let Some(m) = m {
            let st = &self.state;
            let field = st.earth_from_body.transform_vector(&m);
            let horizontal_sq = field.x * field.x + field.y * field.y;
            if horizontal_sq >= MIN_HORIZONTAL_FIELD * MIN_HORIZONTAL_FIELD {
                let innovation = SMatrix::<f64, 1, 1>::new(-field.y.atan2(field.x));
                let vertical = st.earth_from_body.inverse_transform_vector(&Vector3::z());
                let mut h = SMatrix::<f64, 1, 6>::zeros();
                h[(0, 0)] = vertical.x;
                h[(0, 1)] = vertical.y;
                h[(0, 2)] = vertical.z;
                let variance = params.mag_noise_rad_sqrt_s * params.mag_noise_rad_sqrt_s
                    / dt_secs
                    / horizontal_sq;
                self.correct(&innovation, &h, variance);
            }
        }
        self.state.stats.updates += 1;
    }

    state_readout!();

    fn internals(&self) -> FilterInternals {
        let (heading, tilt) = self.heading_tilt_sigma_rad();
        let p = &self.state.covariance;
        let bias_sigma = ((p[(3, 3)] + p[(4, 4)] + p[(5, 5)]).max(0.0) / 3.0).sqrt();
        FilterInternals {
            gyro_bias_rad_per_s: Some(self.state.gyro_bias_rad_per_s),
            accel_disturbed: Some(self.state.accel_deviation > self.params.accel_tolerance),
            scalars: vec![
                ("tilt_sigma_rad", tilt),
                ("heading_sigma_rad", heading),
                ("bias_sigma_rad_per_s", bias_sigma),
                ("accel_deviation", self.state.accel_deviation),
                ("innovation_sigmas", self.state.last_innovation_sigmas),
            ],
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
