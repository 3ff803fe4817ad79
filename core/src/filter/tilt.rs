//! Accelerometer-only tilt: roll and pitch from the direction of the specific force, heading 0.
//!
//! At rest the accelerometer reads `f = body_from_earth · (0, 0, −g)` (up, NED). With intrinsic
//! Z-Y-X angles and yaw 0 (NXP AN3461, "Tilt Sensing Using a Three-Axis Accelerometer", in the
//! NED form):
//!
//! ```text
//! pitch θ = atan2(f_x, √(f_y² + f_z²))
//! roll  φ = atan2(−f_y, −f_z)
//! earth_from_body = R_y(θ) · R_x(φ)
//! ```
//!
//! Optionally the accelerometer vector is first low-pass filtered, `f̄ ← f̄ + α (f − f̄)` with
//! `α = dt / (τ + dt)` (a first-order filter of time constant `τ`), which trades lag for
//! noise. Linear acceleration is indistinguishable from tilt here: the estimate is only right
//! for a body at rest or moving uniformly. The gyro and magnetometer are not read.
//!
//! Parameters ([`TiltParams`]) and state ([`TiltState`]) are apart; `α` is derived per sample.

use super::common::{low_pass, nonzero, state_readout};
use super::params::filter_params;
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    earth_from_body_from_tilt,
};
use nalgebra::{UnitQuaternion, Vector3};

filter_params! {
    /// Parameters of [`Tilt`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct TiltParams {
        /// Low-pass time constant `τ` of the accelerometer. 0 (default): every reading gives
        /// the tilt directly (no lag, all the noise); larger values smooth the noise and linear
        /// acceleration but lag by about `τ`.
        #[param(unit = "s", min = 0.0, max = 60.0)]
        pub tau_secs: f64 = 0.0,
    }
}

/// The evolving state of [`Tilt`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TiltState {
    /// The (filtered) accelerometer reading the tilt is computed from, m/s², body frame;
    /// `None` before the first usable reading.
    pub accel_m_per_s2: Option<Vector3<f64>>,
    /// Orientation estimate, `earth_from_body`, NED (heading 0).
    pub earth_from_body: UnitQuaternion<f64>,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

/// Accelerometer-only roll/pitch (see the module docs).
///
/// A non-finite or zero accelerometer reading is ignored and counted (the last tilt is held);
/// with `τ > 0` an unusable `dt_secs` restarts the low-pass at the new reading and is counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tilt {
    params: TiltParams,
    state: TiltState,
}

impl Tilt {
    /// A filter with validated parameters.
    pub fn new(params: TiltParams) -> Result<Self, FilterError> {
        params.check()?;
        Ok(Self {
            params,
            state: TiltState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &TiltParams {
        &self.params
    }

    /// The state.
    pub fn state(&self) -> &TiltState {
        &self.state
    }
}

impl OrientationFilter for Tilt {
    fn reset(&mut self) {
        self.state = TiltState::default();
    }

    fn feed(&mut self, input: &FilterInput) {
        let FilterInput {
            dt_secs,
            accel_m_per_s2,
            ..
        } = *input;
        let st = &mut self.state;
        let Some(a) = nonzero(accel_m_per_s2, &mut st.stats.rejected_accel) else {
            return;
        };
        let mut bad_dt = false;
        let filtered = low_pass(
            st.accel_m_per_s2,
            a,
            self.params.tau_secs,
            dt_secs,
            &mut bad_dt,
        );
        if bad_dt {
            st.stats.skipped_bad_dt += 1;
        }
        if let Some(q) = earth_from_body_from_tilt(filtered) {
            st.accel_m_per_s2 = Some(filtered);
            st.earth_from_body = q;
            st.stats.updates += 1;
        }
    }

    state_readout!();

    fn internals(&self) -> FilterInternals {
        FilterInternals {
            scalars: self
                .state
                .accel_m_per_s2
                .map(|a| vec![("accel_norm_m_per_s2", a.norm())])
                .unwrap_or_default(),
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
