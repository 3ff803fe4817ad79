//! How much of each gyro axis's scale the turns of a guided session observe: the one measure
//! that decides [`ImuCalibError::Unobserved`] and that a guided page can show as the session
//! goes (it needs no fit, and costs one pass over the samples).
//!
//! The fit learns a gyro axis's scale from how far a turn between two still attitudes carries
//! the first attitude's gravity direction: integrating the gyro with the scale `1 + δ` on axis
//! `i` turns the body, to first order, by `δ·G_i` more, where `G_i = Σ R_k·e_i·ω_i·dt` (`R_k`
//! the turn from the start of the turn to step `k`, in the start's body frame), and that moves
//! the predicted gravity direction `u` by `δ·|G_i × u|`. So `|G_i × u|` is the angle of turn
//! about axis `i` that the gravity direction sees: for one turn about a level axis it is the
//! angle turned; a turn about the vertical (spinning the board flat on a table) gives
//! nothing, and so does a turn there and back again within one move, however far it went. The
//! measure adds it up over every turn from one still attitude to the next.
//!
//! The rates are the raw gyro's less its bias interpolated between the two still intervals'
//! mean rates, exactly the steps the fit integrates, about the gyro's own axes (the calibrated
//! axes differ from them by the scale and misalignment, a few percent: a measure about them
//! would be known only after a fit, and that fit is least sure where an axis is turned least).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::{ImuCalibError, ImuCalibOptions, StillInterval, steps};
use crate::formats::ImuSample;

/// The turns of one recording of a guided session (see the module docs), rad per gyro axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObservedTurns {
    /// Over the turns from each still interval to the next: what the fit counts.
    pub between_still_rad: Vector3<f64>,
    /// Over the turn since the last still interval (the board moving now, or put down for less
    /// than [`ImuCalibOptions::min_still_secs`]): it joins `between_still_rad` once the board
    /// has been held still that long.
    pub since_last_still_rad: Vector3<f64>,
}

/// The turns of `samples` (one recording) between its still intervals `intervals` (as
/// [`super::still_intervals`] returns them, in order), and since the last of them.
#[must_use]
pub fn observed_turns(samples: &[ImuSample], intervals: &[StillInterval]) -> ObservedTurns {
    let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    let part = |iv: &StillInterval| samples.get(iv.start..iv.end).unwrap_or_default();
    let mean = |iv: &StillInterval, read: &dyn Fn(&ImuSample) -> Option<Vector3<f64>>| {
        let (sum, n) = part(iv)
            .iter()
            .filter_map(read)
            .filter(finite)
            .fold((Vector3::zeros(), 0usize), |(s, n), v| (s + v, n + 1));
        (n > 0).then(|| sum / n as f64)
    };
    // An interval without gyro readings takes the mean rate over all of them, as the fit does.
    let (rest_sum, rest_n) = intervals
        .iter()
        .flat_map(part)
        .filter_map(|s| s.gyro_rad_per_s)
        .filter(finite)
        .fold((Vector3::zeros(), 0usize), |(s, n), v| (s + v, n + 1));
    let rest_bias = rest_sum / rest_n.max(1) as f64;
    let bias = |iv: &StillInterval| mean(iv, &|s| s.gyro_rad_per_s).unwrap_or(rest_bias);
    let up = |iv: &StillInterval| {
        mean(iv, &|s| s.accel_m_per_s2).and_then(|a| a.try_normalize(f64::MIN_POSITIVE))
    };
    let mut out = ObservedTurns::default();
    for pair in intervals.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let Some(up_a) = up(a) else { continue };
        if a.recording == b.recording {
            let ends = (a.end.saturating_sub(1), b.start);
            out.between_still_rad += observed(samples, ends, (bias(a), bias(b)), &up_a);
        }
    }
    if let Some((last, up_last)) = intervals.last().and_then(|iv| Some((iv, up(iv)?))) {
        let b = bias(last);
        let ends = (last.end.saturating_sub(1), samples.len());
        out.since_last_still_rad = observed(samples, ends, (b, b), &up_last);
    }
    out
}

/// `|G_i × u|` of the steps from sample `from` to `to` (module docs), the bias interpolated
/// from `bias.0` to `bias.1`, `up` the gravity direction at the start in the body frame.
fn observed(
    samples: &[ImuSample],
    (from, to): (usize, usize),
    bias: (Vector3<f64>, Vector3<f64>),
    up: &Vector3<f64>,
) -> Vector3<f64> {
    let identity = Matrix3::identity();
    // start_from_now: takes a vector of the body frame now into the frame at the start.
    let mut start_from_now = UnitQuaternion::identity();
    let mut g = Matrix3::<f64>::zeros();
    for (w, dt) in steps(samples, from, to, &identity, bias) {
        let angle = w * dt;
        if !angle.iter().all(|x| x.is_finite()) {
            continue;
        }
        let r: Rotation3<f64> = start_from_now.to_rotation_matrix();
        // Column i: R·e_i·ω_i·dt.
        g += r.matrix() * Matrix3::from_diagonal(&angle);
        start_from_now *= UnitQuaternion::from_scaled_axis(angle);
    }
    Vector3::from_fn(|i, _| g.column(i).cross(up).norm())
}

/// [`ImuCalibError::Unobserved`] for the least-turned axis of `turned_rad` (the
/// [`ObservedTurns::between_still_rad`] of a session, summed over its recordings) that has less
/// than [`ImuCalibOptions::min_turn_rad`]: the check the fit makes before fitting.
///
/// # Errors
/// [`ImuCalibError::Unobserved`] naming that axis (a NaN angle is unobserved too).
pub fn check_turns(
    turned_rad: &Vector3<f64>,
    options: &ImuCalibOptions,
) -> Result<(), ImuCalibError> {
    let short = |i: usize| turned_rad[i].is_nan() || turned_rad[i] < options.min_turn_rad;
    let least = (0..3)
        .filter(|&i| short(i))
        .min_by(|&i, &j| turned_rad[i].total_cmp(&turned_rad[j]));
    match least {
        Some(i) => Err(ImuCalibError::Unobserved {
            axis: ["x", "y", "z"][i],
            turned_deg: turned_rad[i].to_degrees(),
            needed_deg: options.min_turn_rad.to_degrees(),
        }),
        None => Ok(()),
    }
}
