//! Offline (acausal) orientation for whole recordings: a forward–backward smoothing pass.
//!
//! An online filter at sample `k` has seen only samples `0..=k`: it starts unconverged (bias
//! unknown, heading from one reading) and lags disturbances. A recording can be filtered twice,
//! forward and time-reversed, and the two estimates fused per sample (the two-filter smoother,
//! Fraser & Potter 1969, in its simplest, orientation-only form):
//!
//! - **imulab**: the forward pass runs as online. The backward pass starts from the forward
//!   pass's final state (orientation, bias, heading offset, with small uncertainties) and runs
//!   over the samples in reverse order with the gyro reversed: a body that turned at `ω`
//!   forward turns at `−ω` backward, and the measured `ω + b` becomes `−ω − b`, so the backward
//!   filter's bias is `−b`. The estimates are fused by their tilt variances
//!   (`w = 1/σ²` from each pass's covariance): a spherical interpolation from the forward to
//!   the backward estimate at `w_b/(w_f + w_b)`. Near the start the converged backward pass
//!   dominates, near the end the two agree.
//! - **other filters**: a fresh filter runs forward and another backward (they expose no
//!   state to hand over); a 6D backward estimate is first turned about the vertical onto the
//!   forward one (circular mean of the heading difference over the second half), then the two are
//!   blended with the backward weight falling linearly from 1 at the start to 0 at the end.
//!
//! Time steps of the backward pass are the forward ones in reverse order.

use super::metrics::signed_heading_error;
use super::{
    FilterError, Imulab, ImulabParams, OrientationFilter, build_filter, filter_spec, run_filter,
};
use crate::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

/// Uncertainties the backward imulab pass starts with (it continues a converged filter).
const HANDOVER_TILT_SIGMA_RAD: f64 = 0.01;
const HANDOVER_BIAS_SIGMA_RAD_PER_S: f64 = 0.002;

/// The samples in reverse order with reversed gyro and times mirrored (`t' = t_end − t`), so
/// that consecutive differences stay positive.
///
/// A filter integrates sample `k`'s gyro over the interval *before* it, `(t_{k−1}, t_k]`. Run
/// backwards, the step that arrives at original sample `k` covers `(t_k, t_{k+1}]`, whose rate
/// is sample `k + 1`'s: so the reversed sample for `k` carries `−ω_{k+1}` (the last keeps its
/// own). Without this shift the backward pass lags by one sample (≈ 1° at 300 °/s and
/// 285 Hz). Repeated (sample-and-hold) magnetometer readings are dropped, see below.
fn reversed(samples: &[ImuSample]) -> Vec<ImuSample> {
    let t_end = samples.last().map_or(0.0, |s| s.time_secs);
    (0..samples.len())
        .rev()
        .filter_map(|k| {
            let s = samples.get(k)?;
            let next = samples.get(k + 1).unwrap_or(s);
            // A sample-and-hold magnetometer repeats each reading after it was taken; backwards
            // the first sample of such a run would be its *last* one, a stale reading. Show
            // each reading only where it first appeared.
            let repeat = k > 0
                && samples
                    .get(k - 1)
                    .and_then(|p| p.mag_ut)
                    .map(|m| m.map(f64::to_bits))
                    == s.mag_ut.map(|m| m.map(f64::to_bits));
            Some(ImuSample {
                time_secs: t_end - s.time_secs,
                gyro_rad_per_s: next.gyro_rad_per_s.map(|w| -w),
                mag_ut: if repeat { None } else { s.mag_ut },
                ..*s
            })
        })
        .collect()
}

/// Smooth a whole recording with the filter called `name` and its default parameters
/// (`use_mag`: 9D where the filter can). One orientation per sample, `earth_from_body` NED.
pub fn smooth(
    name: &str,
    use_mag: bool,
    samples: &[ImuSample],
) -> Result<Vec<UnitQuaternion<f64>>, FilterError> {
    smooth_with_params(name, use_mag, samples, &[])
}

/// [`smooth`] with parameters set by name (as [`OrientationFilter::set_parameter`]); names a
/// filter does not have are ignored, invalid values are an error.
pub fn smooth_with_params(
    name: &str,
    use_mag: bool,
    samples: &[ImuSample],
    params: &[(String, f64)],
) -> Result<Vec<UnitQuaternion<f64>>, FilterError> {
    let spec = filter_spec(name)?;
    let configure = |f: &mut dyn OrientationFilter| -> Result<(), FilterError> {
        for (p, v) in params {
            match f.set_parameter(p, *v) {
                Ok(()) | Err(FilterError::UnknownParameter { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    };
    if spec.name == "imulab" {
        let mut fwd = Imulab::new(ImulabParams {
            use_mag,
            ..ImulabParams::default()
        })?;
        configure(&mut fwd)?;
        return Ok(smooth_imulab(fwd, samples));
    }
    let mut fwd = build_filter(spec.name, use_mag)?;
    configure(fwd.as_mut())?;
    let mut bwd = build_filter(spec.name, use_mag)?;
    configure(bwd.as_mut())?;
    let f = run_filter(fwd.as_mut(), samples);
    let mut b = run_filter(bwd.as_mut(), &reversed(samples));
    b.reverse();
    let n = f.len();
    if !use_mag || spec.needs.mag_required {
        // Align the backward heading to the forward one over the second half.
        let (s, c) = f[n / 2..]
            .iter()
            .zip(&b[n / 2..])
            .fold((0.0, 0.0), |(s, c), (qf, qb)| {
                let psi = signed_heading_error(&(qf * qb.inverse()));
                (s + psi.sin(), c + psi.cos())
            });
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), f64::atan2(s, c));
        for q in &mut b {
            *q = turn * *q;
        }
    }
    Ok(f.iter()
        .zip(&b)
        .enumerate()
        .map(|(k, (qf, qb))| {
            let w_b = if n > 1 {
                1.0 - k as f64 / (n - 1) as f64
            } else {
                0.0
            };
            qf.try_slerp(qb, w_b, 1e-12).unwrap_or(*qf)
        })
        .collect())
}

fn tilt_var(f: &Imulab) -> f64 {
    let p = &f.state().covariance;
    (p[(0, 0)] + p[(1, 1)]).max(1e-18)
}

fn smooth_imulab(mut fwd: Imulab, samples: &[ImuSample]) -> Vec<UnitQuaternion<f64>> {
    let mut bwd = fwd.clone();
    let mut f = Vec::with_capacity(samples.len());
    let mut f_var = Vec::with_capacity(samples.len());
    let mut prev: Option<f64> = None;
    for s in samples {
        let dt = prev.map_or(0.0, |t| s.time_secs - t);
        fwd.update(
            dt,
            s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros),
            s.accel_m_per_s2,
            s.mag_ut,
        );
        if s.time_secs.is_finite() {
            prev = Some(s.time_secs);
        }
        f.push(fwd.earth_from_body());
        f_var.push(tilt_var(&fwd));
    }
    // Hand the converged state over to the backward pass.
    let st = fwd.state();
    bwd.set_state(
        st.q6,
        -st.bias_rad_per_s,
        HANDOVER_TILT_SIGMA_RAD,
        HANDOVER_BIAS_SIGMA_RAD_PER_S,
    );
    bwd.set_mag_state(st.mag);
    // The gyro scale error is the same backwards (the reversed gyro reads (1 + k)·(−ω) − b):
    // hand it over with the forward pass's final uncertainty (6D only; a no-op otherwise).
    let scale_sigma = (6..9)
        .map(|i| st.covariance[(i, i)])
        .fold(0.0, f64::max)
        .sqrt();
    bwd.set_gyro_scale_error(st.gyro_scale_error, scale_sigma);
    let mut out = vec![UnitQuaternion::identity(); samples.len()];
    let rev = reversed(samples);
    let mut prev: Option<f64> = None;
    for (i, s) in rev.iter().enumerate() {
        let k = samples.len() - 1 - i;
        let dt = prev.map_or(0.0, |t| s.time_secs - t);
        bwd.update(
            dt,
            s.gyro_rad_per_s.unwrap_or_else(Vector3::zeros),
            s.accel_m_per_s2,
            s.mag_ut,
        );
        if s.time_secs.is_finite() {
            prev = Some(s.time_secs);
        }
        let (qf, vf) = (f[k], f_var[k]);
        let qb = bwd.earth_from_body();
        let vb = tilt_var(&bwd);
        let w_b = vf / (vf + vb);
        out[k] = qf.try_slerp(&qb, w_b, 1e-12).unwrap_or(qf);
    }
    out
}
