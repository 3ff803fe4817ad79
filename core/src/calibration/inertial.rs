//! Accelerometer calibration and gyroscope bias at rest.

use super::{CalibError, MagCalibration, coverage, fit_four, fit_seven, fit_ten};
use nalgebra::Vector3;

/// An accelerometer calibration `a_cal = matrix · (a_raw − offset)` with `|a_cal| = gravity`
/// at rest (same equation as the magnetometer's `m_cal = soft_iron · (m_raw − hard_iron)`).
#[derive(Clone, Debug, PartialEq)]
pub struct AccelCalibration {
    /// Offset (bias) in raw units, subtracted first.
    pub offset: Vector3<f64>,
    /// Symmetric scale and cross-axis matrix, (output units)/(raw units).
    pub matrix: nalgebra::Matrix3<f64>,
    /// The underlying ellipsoid fit (its `field_strength` is `gravity`).
    pub fit: MagCalibration,
}

/// Calibrates an accelerometer from readings at rest in many orientations (a 6- or 12-position
/// session, or a slow tumbling recording): offset, scale and (with enough distinct orientations)
/// cross-axis terms, with `gravity` (output units, e.g. 9.80665 m/s² or 1 g) as the known
/// norm. With readings in fewer than 12 of the 100 direction regions (e.g. a 6-position session)
/// only offset and per-axis scale are fitted (7 elements), otherwise the full 10-element model.
pub fn calibrate_accel(
    readings: &[Vector3<f64>],
    gravity: f64,
) -> Result<AccelCalibration, CalibError> {
    if !(gravity.is_finite() && gravity > 0.0) {
        return Err(CalibError::InvalidOption {
            name: "gravity",
            value: gravity,
            expected: "a finite value > 0",
        });
    }
    let four = fit_four(readings)?;
    let regions = coverage(&four.apply_all(readings))
        .region_counts
        .iter()
        .filter(|&&c| c > 0)
        .count();
    let fit = if regions >= 12 {
        fit_ten(readings).or_else(|_| fit_seven(readings))?
    } else {
        fit_seven(readings)?
    };
    let fit = fit.with_field_strength(gravity)?;
    Ok(AccelCalibration {
        offset: fit.hard_iron,
        matrix: fit.soft_iron,
        fit,
    })
}

/// Gyroscope bias from the still parts of a recording.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroBias {
    /// Mean angular rate over the still windows, rad/s (subtract it from readings).
    pub bias_rad_per_s: Vector3<f64>,
    /// Per-axis standard deviation over those samples, rad/s.
    pub std_rad_per_s: Vector3<f64>,
    /// Samples used.
    pub samples_used: usize,
}

/// A gyro reading beyond this (rad/s, any axis) is not a rate: its window is skipped like one
/// with a non-finite reading. Below it the sums of readings and their squares cannot overflow
/// (a still window of 1e308 rad/s readings once summed to ∞, found by fuzzing).
const MAX_GYRO_READING_RAD_PER_S: f64 = 1e100;

/// Gyro bias at rest: splits the readings (rad/s) into windows of `window` samples, keeps the
/// windows whose per-axis standard deviation is below `max_std_rad_per_s` (the board was
/// still), and averages them. Non-finite readings, and readings beyond 1e100 rad/s, spoil only
/// their window.
pub fn gyro_bias_at_rest(
    gyro_rad_per_s: &[Vector3<f64>],
    window: usize,
    max_std_rad_per_s: f64,
) -> Result<GyroBias, CalibError> {
    if window < 2 {
        return Err(CalibError::InvalidOption {
            name: "window",
            value: window as f64,
            expected: "at least 2 samples",
        });
    }
    let mut sum = Vector3::zeros();
    let mut sum2 = Vector3::zeros();
    let mut count = 0_usize;
    for chunk in gyro_rad_per_s.chunks_exact(window) {
        if chunk
            .iter()
            .any(|g| !g.iter().all(|v| v.abs() <= MAX_GYRO_READING_RAD_PER_S))
        {
            continue;
        }
        let n = chunk.len() as f64;
        let mean: Vector3<f64> = chunk.iter().sum::<Vector3<f64>>() / n;
        let var: Vector3<f64> = chunk
            .iter()
            .map(|g| (g - mean).component_mul(&(g - mean)))
            .sum::<Vector3<f64>>()
            / n;
        if var.iter().all(|v| v.sqrt() < max_std_rad_per_s) {
            sum += chunk.iter().sum::<Vector3<f64>>();
            sum2 += chunk
                .iter()
                .map(|g| g.component_mul(g))
                .sum::<Vector3<f64>>();
            count += chunk.len();
        }
    }
    if count == 0 {
        return Err(CalibError::TooFewPoints {
            model: "gyro bias (still windows)",
            needed: window,
            got: 0,
        });
    }
    let n = count as f64;
    let mean = sum / n;
    let var = sum2 / n - mean.component_mul(&mean);
    Ok(GyroBias {
        bias_rad_per_s: mean,
        std_rad_per_s: var.map(|v| v.max(0.0).sqrt()),
        samples_used: count,
    })
}
