//! Small pieces the filters of the family share: input screening (non-finite and zero vectors,
//! unusable `dt_secs`), parameter tables, and the NED "up" direction.
//!
//! Each filter keeps its own parameters and state; these helpers only avoid writing the same
//! screening rules five times, so that every filter treats bad input alike: a non-finite gyro
//! skips the sample (its time is carried to the next good one), a non-finite or zero
//! accelerometer or magnetometer reading is ignored and counted, a `dt_secs` that is not finite,
//! ≤ 0 or above the filter's maximum skips the sample.

use super::{FilterError, FilterStats, ParamInfo};
use nalgebra::Vector3;

/// The unit vector of `v`, or `None` (counted in `rejected`) when `v` is non-finite or zero.
/// `None` input is no reading and is not counted.
pub(crate) fn unit(v: Option<Vector3<f64>>, rejected: &mut u64) -> Option<Vector3<f64>> {
    let v = v?;
    let n = v.norm();
    if n.is_finite() && n > 1e-12 {
        Some(v / n)
    } else {
        *rejected += 1;
        None
    }
}

/// Whether every component of `v` is finite.
pub(crate) fn finite(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The time step to integrate over, or `None` (counted as `skipped_bad_dt`) when `dt_secs` is
/// unusable. Time carried over from skipped samples (`pending_dt_secs`) is added and consumed.
pub(crate) fn usable_dt(
    dt_secs: f64,
    pending_dt_secs: &mut f64,
    max_dt_secs: f64,
    stats: &mut FilterStats,
) -> Option<f64> {
    if !(dt_secs.is_finite() && dt_secs > 0.0) {
        stats.skipped_bad_dt += 1;
        return None;
    }
    let dt_secs = dt_secs + std::mem::take(pending_dt_secs);
    if dt_secs > max_dt_secs {
        stats.skipped_bad_dt += 1;
        return None;
    }
    Some(dt_secs)
}

/// A sample whose gyro is not finite: count it and carry its `dt_secs` (when usable and the
/// filter is running) to the next good sample.
pub(crate) fn skip_non_finite_gyro(
    dt_secs: f64,
    initialised: bool,
    pending_dt_secs: &mut f64,
    stats: &mut FilterStats,
) {
    stats.skipped_non_finite += 1;
    if dt_secs.is_finite() && dt_secs > 0.0 && initialised {
        *pending_dt_secs += dt_secs;
    }
}

/// Angular rate above which a repeated magnetometer reading counts as stale, rad/s (≈ 3 °/s),
/// as in [`super::Mahony`].
pub(crate) const REPEATED_MAG_MIN_RATE_RAD_PER_S: f64 = 0.05;

/// Whether `mag_ut` repeats `last_mag_ut` bit for bit while the body turns (a stale
/// sample-and-hold reading); updates `last_mag_ut`.
pub(crate) fn stale_mag(
    enabled: bool,
    gyro_rad_per_s: &Vector3<f64>,
    mag_ut: Option<Vector3<f64>>,
    last_mag_ut: &mut Option<Vector3<f64>>,
) -> bool {
    let repeated = enabled
        && mag_ut.is_some()
        && gyro_rad_per_s.norm() > REPEATED_MAG_MIN_RATE_RAD_PER_S
        && mag_ut.map(|m| m.map(f64::to_bits)) == last_mag_ut.map(|m| m.map(f64::to_bits));
    if mag_ut.is_some() {
        *last_mag_ut = mag_ut;
    }
    repeated
}

/// Look up `name` in `params` and check `value` against its range: the parameter's static name
/// on success.
pub(crate) fn check_parameter(
    params: &[ParamInfo],
    name: &str,
    value: f64,
) -> Result<&'static str, FilterError> {
    let info =
        params
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| FilterError::UnknownParameter {
                name: name.to_owned(),
            })?;
    if !(value.is_finite() && value >= info.min && value <= info.max) {
        return Err(FilterError::InvalidParameter {
            name: info.name,
            value,
            reason: "outside the parameter's range",
        });
    }
    Ok(info.name)
}

/// Check every parameter's current value against its range (for constructors).
pub(crate) fn check_all(params: &[ParamInfo]) -> Result<(), FilterError> {
    for p in params {
        check_parameter(params, p.name, p.value)?;
    }
    Ok(())
}

/// The flag value of a boolean parameter shown as a number (0 or 1).
pub(crate) fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// A boolean parameter's `ParamInfo` (range 0–1, values ≥ 0.5 mean yes).
pub(crate) fn flag_param(
    name: &'static str,
    default: bool,
    value: bool,
    doc: &'static str,
) -> ParamInfo {
    ParamInfo {
        name,
        unit: "",
        default: flag(default),
        min: 0.0,
        max: 1.0,
        value: flag(value),
        doc,
    }
}

/// The `max_dt_secs` parameter every gyro-integrating filter has.
pub(crate) fn max_dt_param(default: f64, value: f64) -> ParamInfo {
    ParamInfo {
        name: "max_dt_secs",
        unit: "s",
        default,
        min: 1e-6,
        max: 3600.0,
        value,
        doc: "Largest time step accepted: a sample after a longer gap is skipped and counted \
              (the orientation is held across the gap).",
    }
}

/// "Up" in NED: the direction the accelerometer reads at rest, `(0, 0, −1)`.
pub(crate) const UP_NED: Vector3<f64> = Vector3::new(0.0, 0.0, -1.0);
