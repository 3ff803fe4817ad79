//! Gyro-only integration: the orientation follows the angular rate alone, drifting with the
//! gyro's bias and noise (the baseline every fusion filter improves on).
//!
//! With `q = earth_from_body` (NED) and the body rate `ω` constant over the step,
//!
//! ```text
//! q ← q ⊗ exp(ω·dt)          exp(v) = (cos(|v|/2), sin(|v|/2)·v/|v|), exact for constant ω
//! ```
//!
//! The start orientation is the first sample's accelerometer tilt (and magnetometer heading
//! when `use_mag`), [`initial_earth_from_body`], or identity when `init_from_accel` is off or
//! the first sample has no usable accelerometer. After that the accelerometer and magnetometer
//! are never read.
//!
//! Parameters ([`GyroParams`]) and state ([`GyroState`]) are apart; there are no derived
//! coefficients.

use super::common::{begin_update, gyro_bookkeeping, state_readout, unit};
use super::fast_math::scaled_axis;
use super::params::filter_params;
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    initial_earth_from_body,
};
use nalgebra::UnitQuaternion;

filter_params! {
    /// Parameters of [`GyroIntegration`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct GyroParams {
        /// Take the start orientation from the first sample's accelerometer tilt (and
        /// magnetometer heading when `use_mag`); off: start at identity (body axes = NED axes).
        /// Default on.
        #[param(flag)]
        pub init_from_accel: bool = true,
        /// The first magnetometer reading sets the start heading; off: heading 0. Default on.
        #[param(flag)]
        pub use_mag: bool = true,
        #[param(max_dt)]
        pub max_dt_secs: f64 = 1.0,
    }
}

/// The evolving state of [`GyroIntegration`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GyroState {
    /// Orientation estimate, `earth_from_body`, NED.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Whether the first sample has set the start orientation.
    pub initialised: bool,
    /// Time of samples skipped for a non-finite gyro, seconds, integrated with the next good
    /// sample.
    pub pending_dt_secs: f64,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

/// Gyro-only integration (see the module docs).
///
/// A non-finite gyro skips the sample (its time is integrated with the next good sample's
/// rate); an unusable `dt_secs` skips the sample; both are counted, never a panic.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GyroIntegration {
    params: GyroParams,
    state: GyroState,
}

impl GyroIntegration {
    /// A filter with validated parameters.
    pub fn new(params: GyroParams) -> Result<Self, FilterError> {
        params.check()?;
        Ok(Self {
            params,
            state: GyroState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &GyroParams {
        &self.params
    }

    /// The state.
    pub fn state(&self) -> &GyroState {
        &self.state
    }

    /// Set the orientation (e.g. a known start); marks the filter initialised.
    pub fn set_earth_from_body(&mut self, earth_from_body: UnitQuaternion<f64>) {
        self.state.earth_from_body = earth_from_body;
        self.state.initialised = true;
    }
}

gyro_bookkeeping!(GyroIntegration);

impl OrientationFilter for GyroIntegration {
    fn reset(&mut self) {
        self.state = GyroState::default();
    }

    fn feed(&mut self, input: &FilterInput) {
        let (dt_secs, gyro_rad_per_s, accel_m_per_s2, mag_ut) = input.parts();
        // The accelerometer and magnetometer are read (and screened) only for the start.
        let Some((dt_secs, ())) = begin_update(
            self,
            dt_secs,
            &gyro_rad_per_s,
            |_| (),
            |f, ()| {
                let st = &mut f.state;
                st.initialised = true;
                if f.params.init_from_accel {
                    let a = unit(accel_m_per_s2, &mut st.stats.rejected_accel);
                    let m = if f.params.use_mag {
                        unit(mag_ut, &mut st.stats.rejected_mag)
                    } else {
                        None
                    };
                    if let Some(q0) = a.and_then(|a| initial_earth_from_body(a, m)) {
                        st.earth_from_body = q0;
                    }
                }
                // The first sample only sets the start, with or without a usable reading.
                true
            },
        ) else {
            return;
        };
        let st = &mut self.state;
        let q = st.earth_from_body * scaled_axis(gyro_rad_per_s * dt_secs);
        st.earth_from_body = UnitQuaternion::new_normalize(q.into_inner());
        st.stats.updates += 1;
    }

    state_readout!();

    fn internals(&self) -> FilterInternals {
        FilterInternals::default()
    }

    fn parameters(&self) -> Vec<ParamInfo> {
        self.params.parameters()
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), FilterError> {
        self.params.set(name, value)
    }
}
