//! The still intervals of a guided session, found from the accelerometer's and the gyro's
//! variance against the initial rest's: the still attitudes the fit uses, and every still run
//! however short for a guided page.

use nalgebra::Vector3;

use super::{ImuCalibError, ImuCalibOptions, StillInterval, check_options, rate_hz};
use crate::formats::ImuSample;

/// The still intervals of `samples`: windows whose accelerometer variance (the norm of the
/// per-axis variances) stays below `threshold_factor` times that of the initial rest, and whose
/// gyro variance does likewise where there is a gyro, at least `min_still_secs` long, each
/// trimmed by half a window at both ends. These are the still attitudes the fit uses.
///
/// The gyro's test is what keeps a slow turn out: turning at a few degrees a second hardly
/// changes the accelerometer's reading within a window, but it changes the rate far beyond the
/// gyro's noise, and a turn inside a "still" interval is a turn the fit never integrates.
pub fn still_intervals(
    samples: &[ImuSample],
    options: &ImuCalibOptions,
) -> Result<Vec<StillInterval>, ImuCalibError> {
    Ok(still_runs(samples, options)?
        .into_iter()
        .filter(|run| run.long_enough)
        .map(|run| run.interval)
        .collect())
}

/// A run of still samples found by [`still_runs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StillRun {
    /// The run, trimmed by half a window at both ends.
    pub interval: StillInterval,
    /// At least [`ImuCalibOptions::min_still_secs`] long: one of [`still_intervals`].
    pub long_enough: bool,
}

/// Every still run of `samples` however short, in order, each with whether it is long enough
/// to be one of [`still_intervals`] (which are exactly the long enough ones): for a guided page
/// that shows a pose from its first moment and counts the turns as the fit will, from one
/// pass of the still detection.
pub fn still_runs(
    samples: &[ImuSample],
    options: &ImuCalibOptions,
) -> Result<Vec<StillRun>, ImuCalibError> {
    check_options(options)?;
    let series = |read: &dyn Fn(&ImuSample) -> Option<Vector3<f64>>| -> Vec<Vector3<f64>> {
        samples
            .iter()
            .map(|s| read(s).unwrap_or_else(|| Vector3::repeat(f64::NAN)))
            .collect()
    };
    let accel = series(&|s| s.accel_m_per_s2);
    let gyro = series(&|s| s.gyro_rad_per_s);
    let any_finite = |v: &[Vector3<f64>]| v.iter().any(|a| a.iter().all(|x| x.is_finite()));
    if !any_finite(&accel) {
        return Err(ImuCalibError::MissingSensor {
            sensor: "accelerometer",
        });
    }
    let rate_hz = rate_hz(samples).ok_or(ImuCalibError::NoInitialRest {
        needed_secs: options.initial_rest_secs,
    })?;
    let half = ((options.window_secs * rate_hz / 2.0).round() as usize).max(1);
    let init = (options.initial_rest_secs * rate_hz).round() as usize;
    if init < 2 * half + 2 || init > samples.len() {
        return Err(ImuCalibError::NoInitialRest {
            needed_secs: options.initial_rest_secs,
        });
    }
    let variance = |v: &[Vector3<f64>], from: usize, to: usize| -> f64 {
        let n = (to - from) as f64;
        let mean = v[from..to].iter().sum::<Vector3<f64>>() / n;
        let var = v[from..to]
            .iter()
            .map(|a| (a - mean).component_mul(&(a - mean)))
            .sum::<Vector3<f64>>()
            / n;
        var.norm()
    };
    let accel_threshold = options.threshold_factor * variance(&accel, 0, init).max(1e-12);
    if !accel_threshold.is_finite() {
        return Err(ImuCalibError::NoInitialRest {
            needed_secs: options.initial_rest_secs,
        });
    }
    // A gyro quantised so coarsely that it reads one value at rest still flickers by a step
    // when still later: the floor, (1e-4 rad/s)², is far below any turn by hand.
    let gyro_threshold = {
        let v = variance(&gyro, 0, init);
        (any_finite(&gyro) && v.is_finite()).then(|| options.threshold_factor * v.max(1e-8))
    };
    let still: Vec<bool> = (0..samples.len())
        .map(|k| {
            let (from, to) = (k.saturating_sub(half), (k + half + 1).min(samples.len()));
            let a = variance(&accel, from, to);
            let gyro_still = gyro_threshold.is_none_or(|limit| {
                let g = variance(&gyro, from, to);
                // A window without gyro readings leaves the accelerometer to decide.
                g.is_nan() || g < limit
            });
            a.is_finite() && a < accel_threshold && gyro_still
        })
        .collect();
    let min_len = (options.min_still_secs * rate_hz).round() as usize;
    let mut out = Vec::new();
    let mut k = 0;
    while k < still.len() {
        if !still[k] {
            k += 1;
            continue;
        }
        let start = k;
        while k < still.len() && still[k] {
            k += 1;
        }
        let (s, e) = (start + half, k.saturating_sub(half));
        if e > s {
            out.push(StillRun {
                interval: StillInterval {
                    recording: 0,
                    start: s,
                    end: e,
                },
                long_enough: e - s >= min_len,
            });
        }
    }
    Ok(out)
}
