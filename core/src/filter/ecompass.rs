//! Accelerometer + magnetometer eCompass: tilt-compensated heading and the inclination angle δ,
//! as NXP's 6DOF "eCompass" (NXP Sensor Fusion Library, `feCompassNED`; application note
//! AN4248, "Implementing a Tilt-Compensated eCompass using Accelerometer and Magnetometer
//! Sensors"). No gyro: every reading gives the orientation directly.
//!
//! With `d = −f/|f|` the measured "down" (the accelerometer reads up, NED) and `m` the
//! magnetometer reading, both body frame:
//!
//! ```text
//! east  = (d × m) / |d × m|
//! north = east × d
//! earth_from_body = [north; east; down]   (rows: the earth axes in body coordinates)
//! δ = asin(d · m / |m|)                   inclination of the field, positive down
//! ```
//!
//! which is NXP's construction (their `fGp` is gravity-positive, i.e. our `d`); the heading is
//! relative to magnetic north. Optionally both vectors are first low-pass filtered,
//! `v̄ ← v̄ + α (v − v̄)`, `α = dt / (τ + dt)`. Between magnetometer readings the last one is
//! used. Linear acceleration tilts the estimate and also corrupts the heading (the tilt
//! compensation is wrong); magnetic disturbances corrupt the heading: this is what the
//! gyro-aided filters improve on.
//!
//! Parameters ([`ECompassParams`]) and state ([`ECompassState`]) are apart.

use super::common::{low_pass, nonzero, state_readout, unit};
use super::params::filter_params;
use super::{
    FilterError, FilterInput, FilterInternals, FilterStats, OrientationFilter, ParamInfo,
    earth_from_body_from_tilt, initial_earth_from_body,
};
use nalgebra::{UnitQuaternion, Vector3};

filter_params! {
    /// Parameters of [`ECompass`].
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct ECompassParams {
        /// Low-pass time constant `τ` of accelerometer and magnetometer. 0 (default): every
        /// reading gives the orientation directly (no lag, all the noise); larger values smooth
        /// noise and short disturbances but lag by about `τ`.
        #[param(unit = "s", min = 0.0, max = 60.0)]
        pub tau_secs: f64 = 0.0,
    }
}

/// The evolving state of [`ECompass`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ECompassState {
    /// The (filtered) accelerometer reading, m/s², body frame; `None` before the first one.
    pub accel_m_per_s2: Option<Vector3<f64>>,
    /// The (filtered) magnetometer reading, µT, body frame; `None` before the first one.
    pub mag_ut: Option<Vector3<f64>>,
    /// Orientation estimate, `earth_from_body`, NED, heading from magnetic north.
    pub earth_from_body: UnitQuaternion<f64>,
    /// Inclination δ of the field below the horizontal, radians (positive down); `None`
    /// before both sensors have been read.
    pub inclination_rad: Option<f64>,
    /// What was done with the input so far.
    pub stats: FilterStats,
}

/// NXP-style 6DOF eCompass (see the module docs).
///
/// Non-finite or zero readings are ignored and counted (the last good one is kept); a field
/// parallel to gravity gives no heading (counted as a rejected magnetometer reading, heading
/// 0 then); with `τ > 0` an unusable `dt_secs` restarts the low-pass at the new reading.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ECompass {
    params: ECompassParams,
    state: ECompassState,
}

impl ECompass {
    /// A filter with validated parameters.
    pub fn new(params: ECompassParams) -> Result<Self, FilterError> {
        params.check()?;
        Ok(Self {
            params,
            state: ECompassState::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ECompassParams {
        &self.params
    }

    /// The state.
    pub fn state(&self) -> &ECompassState {
        &self.state
    }

    /// The inclination δ of the last readings, radians, positive down.
    pub fn inclination_rad(&self) -> Option<f64> {
        self.state.inclination_rad
    }
}

impl OrientationFilter for ECompass {
    fn reset(&mut self) {
        self.state = ECompassState::default();
    }

    fn feed(&mut self, input: &FilterInput) {
        let FilterInput {
            dt_secs,
            accel_m_per_s2,
            mag_ut,
            ..
        } = *input;
        let st = &mut self.state;
        let tau = self.params.tau_secs;
        let mut bad_dt = false;
        let a = nonzero(accel_m_per_s2, &mut st.stats.rejected_accel);
        let new_mag = nonzero(mag_ut, &mut st.stats.rejected_mag);
        if a.is_none() && new_mag.is_none() {
            return;
        }
        if let Some(a) = a {
            st.accel_m_per_s2 = Some(low_pass(st.accel_m_per_s2, a, tau, dt_secs, &mut bad_dt));
        }
        if let Some(m) = new_mag {
            st.mag_ut = Some(low_pass(st.mag_ut, m, tau, dt_secs, &mut bad_dt));
        }
        if bad_dt {
            st.stats.skipped_bad_dt += 1;
        }
        let Some(a) = st.accel_m_per_s2 else {
            return;
        };
        // The low-passed readings can cancel to zero (a reading, then its opposite) even where
        // each reading was usable: no direction then, and no update.
        let mut rejected = 0;
        let Some(down) = unit(Some(-a), &mut rejected) else {
            return;
        };
        let q = match st.mag_ut.and_then(|m| unit(Some(m), &mut rejected)) {
            Some(m_unit) => {
                st.inclination_rad = Some(down.dot(&m_unit).clamp(-1.0, 1.0).asin());
                if down.cross(&m_unit).norm() > 1e-6 {
                    initial_earth_from_body(a, Some(m_unit))
                } else {
                    if new_mag.is_some() {
                        st.stats.rejected_mag += 1;
                    }
                    earth_from_body_from_tilt(a)
                }
            }
            None => earth_from_body_from_tilt(a),
        };
        if let Some(q) = q {
            st.earth_from_body = q;
            st.stats.updates += 1;
        }
    }

    state_readout!();

    fn internals(&self) -> FilterInternals {
        let st = &self.state;
        let mut scalars = Vec::new();
        if let Some(delta) = st.inclination_rad {
            scalars.push(("inclination_rad", delta));
        }
        if let Some(m) = st.mag_ut {
            scalars.push(("field_ut", m.norm()));
        }
        if let Some(a) = st.accel_m_per_s2 {
            scalars.push(("accel_norm_m_per_s2", a.norm()));
        }
        FilterInternals {
            scalars,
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
