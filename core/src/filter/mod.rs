//! Orientation filters.
//!
//! Every filter implements [`OrientationFilter`]: it is fed one sample at a time (gyro in rad/s,
//! accelerometer specific force in m/s², magnetometer in µT, all in the body frame) and reports
//! `earth_from_body` in NED. [`Mahony`] is the basic complementary filter with gyro-bias
//! estimation; [`initial_earth_from_body`] gives an orientation from one accelerometer (and
//! magnetometer) reading, for initialisation or a still device.
//!
//! The family: [`Tilt`] (accelerometer only), [`GyroIntegration`] (gyro only), [`ECompass`]
//! (accelerometer + magnetometer, NXP's 6DOF eCompass), [`Mahony`], [`Madgwick`] and [`Eskf`]
//! (error-state Kalman filter with gyro-bias states), each by name in [`FILTERS`];
//! [`remap`] has the 24 sensor-to-body axis remaps and [`run_filter_remapped`], which applies
//! them and expresses the result in an [`EarthFrame`]. [`Imulab`] is imulab's own filter
//! (the default, [`DEFAULT_FILTER`]): tilt and gyro bias in a Kalman filter, rest detection,
//! accelerometer and magnetometer disturbance rejection. [`offline::smooth`] runs a filter
//! forward and backward over a whole recording; [`metrics`] scores an estimate against a
//! reference orientation as BROAD does.
//!
//! Conventions as in the crate docs: Hamilton quaternions, `earth_from_body * v_body = v_earth`,
//! NED (x north, y east, z down), accelerometer reads +1 g *up* at rest.

mod common;
pub mod compact;
mod ecompass;
mod eskf;
mod fast_math;
mod frame;
mod gyro;
pub mod gyro_error;
mod imulab;
mod init;
mod madgwick;
mod mahony;
pub mod metrics;
pub mod offline;
mod params;
mod registry;
pub mod remap;
mod tilt;

pub use compact::{
    COMPACT_ORIENTATION_BYTES, COMPACT_SAMPLE_BYTES, CompactOrientations, CompactRecording,
    OrientationStore, SampleSource,
};
pub use ecompass::{ECompass, ECompassParams, ECompassState};
pub use eskf::{Eskf, EskfParams, EskfState};
pub use fast_math::TrackedInvSqrt;
pub use frame::EarthFrame;
pub use gyro::{GyroIntegration, GyroParams, GyroState};
pub use imulab::{
    BiasLowPass, EarthLowPass, Imulab, ImulabCoefficients, ImulabParams, ImulabState, MagState,
};
pub use init::{earth_from_body_from_tilt, initial_earth_from_body};
pub use madgwick::{Madgwick, MadgwickParams, MadgwickState};
pub use mahony::{Mahony, MahonyParams, MahonyState};
pub use registry::{DEFAULT_FILTER, FILTERS, FilterSpec, SensorNeeds, build_filter, filter_spec};
pub use remap::{AxisRemap, RemapError, SensorRemap, StreamingRun, run_filter_remapped};
pub use tilt::{Tilt, TiltParams, TiltState};

use crate::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};
use thiserror::Error;

/// One sample as a filter takes it, body frame: the time since the previous sample, the
/// angular rate, and the accelerometer and magnetometer readings (`None` when the sensor has no
/// new reading).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterInput {
    /// Time since the previous sample, seconds.
    pub dt_secs: f64,
    /// Angular rate, rad/s.
    pub gyro_rad_per_s: Vector3<f64>,
    /// Specific force, m/s².
    pub accel_m_per_s2: Option<Vector3<f64>>,
    /// Magnetic field, µT.
    pub mag_ut: Option<Vector3<f64>>,
}

/// A [`FilterInput`] as its four parts, `(dt_secs, gyro_rad_per_s, accel_m_per_s2, mag_ut)`.
pub type FilterInputParts = (
    f64,
    Vector3<f64>,
    Option<Vector3<f64>>,
    Option<Vector3<f64>>,
);

impl FilterInput {
    /// The four parts, for a filter that names them as local variables.
    #[inline]
    #[must_use]
    pub fn parts(&self) -> FilterInputParts {
        (
            self.dt_secs,
            self.gyro_rad_per_s,
            self.accel_m_per_s2,
            self.mag_ut,
        )
    }
}

/// A sensor-fusion orientation filter.
pub trait OrientationFilter {
    /// Forget all state: the next update initialises again.
    fn reset(&mut self);

    /// Feed one sample (see [`FilterInput`]). Non-finite values and unusable `dt_secs` are
    /// skipped (and counted), never a panic.
    fn feed(&mut self, input: &FilterInput);

    /// [`Self::feed`] with the sample's parts: `dt_secs` is the time since the previous
    /// sample, seconds; `gyro_rad_per_s` the angular rate (rad/s), `accel_m_per_s2` the
    /// specific force (m/s²) and `mag_ut` the magnetic field (µT), all in the body frame,
    /// `None` when the sensor has no new reading.
    #[inline]
    fn update(
        &mut self,
        dt_secs: f64,
        gyro_rad_per_s: Vector3<f64>,
        accel_m_per_s2: Option<Vector3<f64>>,
        mag_ut: Option<Vector3<f64>>,
    ) {
        self.feed(&FilterInput {
            dt_secs,
            gyro_rad_per_s,
            accel_m_per_s2,
            mag_ut,
        });
    }

    /// The current orientation estimate, `earth_from_body`, earth frame NED.
    fn earth_from_body(&self) -> UnitQuaternion<f64>;

    /// What was done with the input so far.
    fn stats(&self) -> FilterStats {
        FilterStats::default()
    }

    /// The internal state worth showing (bias estimate, rest and disturbance flags, gains);
    /// `None` fields are states this filter does not have.
    fn internals(&self) -> FilterInternals {
        FilterInternals::default()
    }

    /// Every tunable parameter with its unit, default, range, documentation and current value,
    /// in a fixed order (for the UI's live parameter editing and `imulab fuse --list`).
    fn parameters(&self) -> Vec<ParamInfo> {
        Vec::new()
    }

    /// Change one parameter by name (as in [`OrientationFilter::parameters`]) while running;
    /// the state is kept. Unknown names and values outside the range are errors, and leave the
    /// filter unchanged.
    fn set_parameter(&mut self, name: &str, _value: f64) -> Result<(), FilterError> {
        Err(FilterError::UnknownParameter {
            name: name.to_owned(),
        })
    }

    /// The magnetometer's calibration changed: readings from now on are corrected differently
    /// (a live session's first fit, or a refit). A filter that learns the field (its norm, dip
    /// or heading reference) forgets it and re-acquires it from the next readings, as at the
    /// start; the orientation and the gyro bias are kept. Default: nothing to forget.
    fn mag_calibration_changed(&mut self) {}
}

/// A filter's internal state for display. Every field is optional: `None` means the filter has
/// no such state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FilterInternals {
    /// Gyro-bias estimate, rad/s, body frame.
    pub gyro_bias_rad_per_s: Option<Vector3<f64>>,
    /// Whether the filter believes the body is at rest.
    pub rest: Option<bool>,
    /// Whether the accelerometer is currently judged disturbed (linear acceleration) and not used.
    pub accel_disturbed: Option<bool>,
    /// Whether the magnetometer is currently judged disturbed (not the earth field) and not used.
    pub mag_disturbed: Option<bool>,
    /// Other named scalars worth plotting (effective gains, innovation norms, …), each with its
    /// unit in the name (`"accel_gain_per_s"`).
    pub scalars: Vec<(&'static str, f64)>,
}

/// One tunable parameter of a filter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Field name, with the unit in it (`"tau_acc_secs"`), as accepted by `set_parameter`.
    pub name: &'static str,
    /// Unit as shown to the user (`"s"`, `"1/s"`, `"rad/s"`, `""` for flags and ratios).
    pub unit: &'static str,
    /// The default value.
    pub default: f64,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// The current value.
    pub value: f64,
    /// What it does: one or two sentences, the effect of small and large values.
    pub doc: &'static str,
}

impl ParamInfo {
    /// Whether this is a yes/no parameter (values ≥ 0.5 mean yes), shown as a checkbox. Derived,
    /// not declared: no unit, the range exactly 0 to 1 and the default 0 or 1 (what every
    /// filter's flags look like; a continuous ratio in 0–1 would need a unit or another range
    /// to stay a number).
    #[expect(
        clippy::float_cmp,
        reason = "exact: flags are built from the literals 0 and 1"
    )]
    pub fn is_flag(&self) -> bool {
        self.unit.is_empty()
            && self.min == 0.0
            && self.max == 1.0
            && (self.default == 0.0 || self.default == 1.0)
    }
}

/// Counters of what a filter did with its input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FilterStats {
    /// Samples used (initialisation included).
    pub updates: u64,
    /// Samples skipped because the gyro had a non-finite component.
    pub skipped_non_finite: u64,
    /// Samples skipped because `dt_secs` was not finite, ≤ 0 or above the filter's maximum.
    pub skipped_bad_dt: u64,
    /// Accelerometer readings ignored (non-finite or zero).
    pub rejected_accel: u64,
    /// Magnetometer readings ignored (non-finite, zero, or parallel to gravity).
    pub rejected_mag: u64,
}

/// Why a filter could not be built or changed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FilterError {
    /// No filter of that name (see [`FILTERS`]).
    #[error("unknown filter `{name}` (known: {known})")]
    UnknownFilter {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// The filter needs a sensor the recording does not have.
    #[error("filter `{filter}` needs the {sensor}, which the recording does not have")]
    MissingSensor {
        /// The filter's name.
        filter: &'static str,
        /// `"gyroscope"`, `"accelerometer"` or `"magnetometer"`.
        sensor: &'static str,
    },
    /// No parameter of that name.
    #[error("unknown filter parameter `{name}`")]
    UnknownParameter {
        /// The name asked for.
        name: String,
    },
    /// A parameter is not finite or out of range.
    #[error("filter parameter `{name}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The parameter's field name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
}

/// Run `filter` over `samples` in order and return `earth_from_body` after each sample.
///
/// `dt_secs` is the difference of consecutive `time_secs` (0 for the first sample, which is
/// then used only to initialise). A sample without gyro is fed with zero angular rate.
pub fn run_filter<F: OrientationFilter + ?Sized>(
    filter: &mut F,
    samples: &[ImuSample],
) -> Vec<UnitQuaternion<f64>> {
    let mut prev_time_secs = None;
    samples
        .iter()
        .map(|s| {
            feed_sample(filter, s, &mut prev_time_secs);
            filter.earth_from_body()
        })
        .collect()
}

/// Feed one sample of a recording to `filter`, the way every run over a recording does: a
/// missing gyro reading is zero rate, and `dt_secs` is the time since `prev_time_secs` (the
/// last finite sample time, `None` before the first: 0), which moves on to this sample's time
/// when it is finite. Returns the `dt_secs` fed.
#[inline]
pub fn feed_sample<F: OrientationFilter + ?Sized>(
    filter: &mut F,
    sample: &ImuSample,
    prev_time_secs: &mut Option<f64>,
) -> f64 {
    let dt_secs = prev_time_secs.map_or(0.0, |t| sample.time_secs - t);
    filter.update(
        dt_secs,
        sample.gyro_rad_per_s.unwrap_or_else(Vector3::zeros),
        sample.accel_m_per_s2,
        sample.mag_ut,
    );
    if sample.time_secs.is_finite() {
        *prev_time_secs = Some(sample.time_secs);
    }
    dt_secs
}
