//! The windows of the recording method and one Gauss–Newton pass over them: where a window's
//! ends are, the turn the calibrated gyro integrates along it, and the residuals and Jacobians
//! of the gravity and field directions at its end.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix3xX, UnitQuaternion, Vector3};

use super::RecordingCalibOptions;
use crate::calibration::{MagCalibration, fit_four, fit_ten};
use crate::formats::ImuSample;

/// One window: its recording, steps `start..end` (sample `k` to `k + 1`), and the directions at
/// its ends.
#[derive(Clone)]
pub(super) struct Window {
    pub(super) recording: usize,
    pub(super) start: usize,
    pub(super) end: usize,
    pub(super) u0: Vector3<f64>,
    pub(super) u1: Vector3<f64>,
    pub(super) m0: Vector3<f64>,
    pub(super) m1: Vector3<f64>,
}

/// What one pass over the windows gives.
pub(super) struct Pass {
    /// Per window: gravity residual, field residual, their Jacobians (3 × parameters).
    pub(super) residuals: Vec<(Vector3<f64>, Vector3<f64>)>,
    pub(super) jacobians: Vec<(Matrix3xX<f64>, Matrix3xX<f64>)>,
    /// Per window, the angle turned about each calibrated axis.
    pub(super) turned: Vec<Vector3<f64>>,
}

/// The windows of one recording whose ends pass the norm checks.
pub(super) fn recording_windows(
    recording: usize,
    samples: &[ImuSample],
    rate_hz: f64,
    options: &RecordingCalibOptions,
) -> Vec<Window> {
    let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    let mags: Vec<Vector3<f64>> = samples
        .iter()
        .filter_map(|s| s.mag_ut)
        .filter(finite)
        .collect();
    // At most a few thousand points for the ellipsoid: evenly spread over the recording.
    let stride = (mags.len() / 4000).max(1);
    let points: Vec<Vector3<f64>> = mags.iter().step_by(stride).copied().collect();
    // The correction whose corrected norms spread least (relative median absolute deviation):
    // the ellipsoid where the motion covers the sphere, the sphere or none where it does not.
    let spread = |cal: &MagCalibration| {
        let norms: Vec<f64> = points.iter().map(|m| cal.apply(m).norm()).collect();
        let mid = median_of(norms.clone());
        median_of(norms.iter().map(|n| (n - mid).abs()).collect()) / mid
    };
    let raw_strength = median_of(points.iter().map(Vector3::norm).collect());
    let Some(mag_cal) = [
        fit_ten(&points).ok(),
        fit_four(&points).ok(),
        Some(MagCalibration::identity(raw_strength)),
    ]
    .into_iter()
    .flatten()
    .filter(|c| spread(c).is_finite())
    .min_by(|a, b| spread(a).total_cmp(&spread(b))) else {
        return Vec::new();
    };
    let median = median_of;
    let g_ref = median(
        samples
            .iter()
            .filter_map(|s| s.accel_m_per_s2)
            .filter(finite)
            .map(|a| a.norm())
            .collect(),
    );
    let b_ref = median(mags.iter().map(|m| mag_cal.apply(m).norm()).collect());
    if !(g_ref > 0.0 && b_ref > 0.0) {
        return Vec::new();
    }
    let half = (options.endpoint_secs * rate_hz / 2.0).round() as usize;
    let length = ((options.window_secs * rate_hz).round() as usize).max(1);
    let mean_at = |k: usize, read: &dyn Fn(&ImuSample) -> Option<Vector3<f64>>| {
        let (from, to) = (k.saturating_sub(half), (k + half + 1).min(samples.len()));
        let v: Vec<Vector3<f64>> = samples[from..to]
            .iter()
            .filter_map(read)
            .filter(finite)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<Vector3<f64>>() / v.len() as f64)
    };
    let end_at = |k: usize| -> Option<(Vector3<f64>, Vector3<f64>)> {
        let a = mean_at(k, &|s| s.accel_m_per_s2)?;
        let m = mag_cal.apply(&mean_at(k, &|s| s.mag_ut)?) / b_ref;
        let ok = (a.norm() / g_ref - 1.0).abs() <= options.accel_norm_tolerance
            && (m.norm() - 1.0).abs() <= options.mag_norm_tolerance;
        ok.then(|| (a.normalize(), m))
    };
    let max_dt = 3.0 / rate_hz;
    let steps_ok = |from: usize, to: usize| {
        (from..to).all(|k| {
            let dt = samples[k + 1].time_secs - samples[k].time_secs;
            dt.is_finite()
                && dt > 0.0
                && dt <= max_dt
                && samples[k].gyro_rad_per_s.is_some_and(|w| finite(&w))
                && samples[k + 1].gyro_rad_per_s.is_some_and(|w| finite(&w))
        })
    };
    // Candidate ends every 50 ms that pass the norm checks; each window runs from one to the
    // first one at least `length` later (at most three times that), and the next window
    // starts after it, so no two windows share an end's data.
    let stride = ((0.05 * rate_hz).round() as usize).max(1);
    let ends: Vec<(usize, Vector3<f64>, Vector3<f64>)> = (half..samples.len().saturating_sub(half))
        .step_by(stride)
        .filter_map(|k| end_at(k).map(|(u, m)| (k, u, m)))
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < ends.len() {
        let (start, u0, m0) = ends[i];
        let found = ends[i + 1..]
            .iter()
            .position(|e| e.0 >= start + length)
            .map(|j| i + 1 + j)
            .filter(|&j| ends[j].0 <= start + 3 * length && steps_ok(start, ends[j].0));
        let Some(j) = found else {
            i += 1;
            continue;
        };
        let (end, u1, m1) = ends[j];
        out.push(Window {
            recording,
            start,
            end,
            u0,
            u1,
            m0,
            m1,
        });
        i = j + 1;
        while i < ends.len() && ends[i].0 <= end + 2 * half {
            i += 1;
        }
    }
    out
}

/// `Σ k·ln(1 + c/k)` over the windows, `c` a window's whitened squared residual.
pub(super) fn robust_cost(pass: &Pass, (sg, sm): (f64, f64), k: f64) -> f64 {
    pass.residuals
        .iter()
        .map(|(rg, rm)| k * (1.0 + (rg.norm_squared() / sg + rm.norm_squared() / sm) / k).ln())
        .sum()
}

/// The median, NaN for none.
fn median_of(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Residuals and Jacobians of every window at parameters `p`.
///
/// Over a window `R = E₁·E₂·…·E_N`, `E_k = exp(ω_k·dt_k)`. Perturbing step `k`'s rate by `δω_k`
/// turns `R` into `R·exp(Q_Nᵀ·Q_k·δω_k·dt_k)` with `Q_k = E₁…E_k`, so the turn's error in the
/// end frame is `δθ = Q_Nᵀ·Σ Q_k·δω_k·dt_k`, and `δω_k = δM·(ω_raw − b) − M·δb` is linear in
/// the parameters. `Rᵀ·u₀` moves by `[Rᵀu₀]×·δθ`, so the residual `u₁ − Rᵀu₀` by minus that.
pub(super) fn evaluate(recordings: &[&[ImuSample]], windows: &[Window], p: &DVector<f64>) -> Pass {
    let n = p.len();
    let m = Matrix3::from_fn(|i, j| p[3 * i + j]);
    let mut pass = Pass {
        residuals: Vec::with_capacity(windows.len()),
        jacobians: Vec::with_capacity(windows.len()),
        turned: Vec::with_capacity(windows.len()),
    };
    for w in windows {
        let samples = recordings[w.recording];
        let b = Vector3::new(
            p[9 + 3 * w.recording],
            p[10 + 3 * w.recording],
            p[11 + 3 * w.recording],
        );
        let mut q = UnitQuaternion::identity();
        let mut a_sum = Matrix3::zeros();
        let mut b_sum = [Matrix3::zeros(); 3];
        let mut turned = Vector3::zeros();
        for k in w.start..w.end {
            // Checked finite when the window was made.
            let (Some(w0), Some(w1)) = (samples[k].gyro_rad_per_s, samples[k + 1].gyro_rad_per_s)
            else {
                continue;
            };
            let dt = samples[k + 1].time_secs - samples[k].time_secs;
            let v = 0.5 * (w0 + w1) - b;
            let omega = m * v;
            turned += omega.abs() * dt;
            q *= UnitQuaternion::from_scaled_axis(omega * dt);
            let qm = *q.to_rotation_matrix().matrix();
            a_sum += qm * dt;
            for (j, bj) in b_sum.iter_mut().enumerate() {
                *bj += qm * (v[j] * dt);
            }
        }
        let rt = q.to_rotation_matrix().matrix().transpose();
        // dθ/dp, 3 × n.
        let mut dtheta = Matrix3xX::zeros(n);
        for i in 0..3 {
            for (j, bj) in b_sum.iter().enumerate() {
                let col = rt * bj.column(i);
                dtheta.fixed_view_mut::<3, 1>(0, 3 * i + j).copy_from(&col);
            }
        }
        let db = -(rt * a_sum * m);
        dtheta
            .fixed_view_mut::<3, 3>(0, 9 + 3 * w.recording)
            .copy_from(&db);
        let pu = rt * w.u0;
        let pm = rt * w.m0;
        let jg = -(pu.cross_matrix()) * &dtheta;
        let jm = -(pm.cross_matrix()) * &dtheta;
        pass.residuals.push((w.u1 - pu, w.m1 - pm));
        pass.jacobians.push((jg, jm));
        pass.turned.push(turned);
    }
    pass
}

/// Each sensor's per-component residual variance, robustly: the median squared residual over
/// that of a χ² with two degrees of freedom (a direction's error lies in the plane across it).
pub(super) fn robust_scales(residuals: &[(Vector3<f64>, Vector3<f64>)]) -> (f64, f64) {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(1.0)
    };
    let chi2_2_median = 2.0 * std::f64::consts::LN_2;
    let g = median(residuals.iter().map(|r| r.0.norm_squared()).collect()) / chi2_2_median;
    let m = median(residuals.iter().map(|r| r.1.norm_squared()).collect()) / chi2_2_median;
    (g.max(1e-18), m.max(1e-18))
}

/// `JᵀWJ`, `JᵀWr` and `Σ w·c` (the weighted whitened squared residuals) over the `free`
/// parameters: a held one, or a recording's bias without windows, has a unit row in `JᵀWJ` and
/// a zero in `JᵀWr`, so its step is zero.
pub(super) fn normal_equations(
    pass: &Pass,
    weights: &[f64],
    (sg, sm): (f64, f64),
    free: &[bool],
) -> (DMatrix<f64>, DVector<f64>, f64) {
    let n = free.len();
    let mut h = DMatrix::zeros(n, n);
    let mut g = DVector::zeros(n);
    let mut wc = 0.0;
    for ((jac, res), &w) in pass.jacobians.iter().zip(&pass.residuals).zip(weights) {
        for (j, r, s) in [(&jac.0, &res.0, sg), (&jac.1, &res.1, sm)] {
            let f = w / s;
            h += j.transpose() * j * f;
            g += j.transpose() * r * f;
            wc += f * r.norm_squared();
        }
    }
    for (i, &f) in free.iter().enumerate() {
        if !f {
            h.row_mut(i).fill(0.0);
            h.column_mut(i).fill(0.0);
            g[i] = 0.0;
        }
        if h[(i, i)] == 0.0 {
            h[(i, i)] = 1.0;
        }
    }
    (h, g, wc)
}
