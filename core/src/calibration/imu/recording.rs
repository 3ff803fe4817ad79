//! Gyroscope calibration from any 9D recording, no guided session: the gyro bias, per-axis
//! scale and cross-axis terms that make the integrated gyro reproduce how the body-frame
//! gravity and magnetic-field directions turn.
//!
//! The recording is cut into windows between ends that pass the norm checks, at least
//! [`RecordingCalibOptions::window_secs`] long, no two sharing an end's data. At each
//! window's two ends the accelerometer (normalised: the gravity direction `u`) and the
//! magnetometer (corrected by the ellipsoid, sphere or no fit over the recording, whichever
//! leaves its norms the least spread, and divided
//! by the field's median strength: `m`) are averaged over a short span. Both are fixed in the
//! earth frame, so the body's turn over the window, `R = ∏ exp(ω_cal·dt)` with
//! `ω_cal = M·(ω_raw − b)`, must carry them into each other: `u₁ = Rᵀ·u₀`, `m₁ = Rᵀ·m₀`. The
//! parameters — `M = T_g·K_g` and one bias `b` per recording (a bias changes between
//! power-ons) — are fitted by Gauss–Newton over every window with the
//! Jacobian integrated along the window (first order in the turn's perturbation), each
//! sensor's residual weighted by its robust scale, and each window by a Cauchy weight, so
//! windows with linear acceleration or a magnetic disturbance count for little. Windows whose
//! accelerometer or field norm is far from the recording's median are left out before the fit.
//!
//! By default only the diagonal of `M` (each axis's scale) is fitted, each axis only where
//! the windows observe it (turned enough, σ small enough), the rest held at the identity with
//! the reason reported ([`GyroAxisFit`]): on real hand-held recordings the cross-axis terms
//! and the less-turned axes' scales are bent by what the model leaves out (the accelerometer's
//! errors, centripetal accelerations, a field not uniform over the room) and disagree between
//! recordings far beyond their σ. [`RecordingCalibOptions::cross_axis`] fits all nine entries.
//!
//! The uncertainties are the fit's covariance `(JᵀWJ)⁻¹` times its reduced χ²; with several
//! recordings, times the square root of the χ²/dof of the recordings' own estimates where it is
//! above 1 (the Birge ratio). The accelerometer
//! is not calibrated by this method; its own errors (scale, non-orthogonality) bend the gravity
//! directions and so bias the gyro estimate.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use thiserror::Error;

use super::{ImuCalibMethod, ImuCalibration, NoiseEstimate};
use crate::formats::ImuSample;

mod windows;
use windows::{
    Pass, Window, evaluate, normal_equations, recording_windows, robust_cost, robust_scales,
};

/// Options of [`calibrate_gyro_from_recordings`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordingCalibOptions {
    /// Shortest window the gyro is integrated over, s (the longest is three times this).
    pub window_secs: f64,
    /// Span the accelerometer and magnetometer are averaged over at a window's ends, s.
    pub endpoint_secs: f64,
    /// A window end is left out when its accelerometer norm differs from the recording's median
    /// norm by more than this fraction (linear acceleration).
    pub accel_norm_tolerance: f64,
    /// Likewise for the corrected field's norm (a magnetic disturbance).
    pub mag_norm_tolerance: f64,
    /// Fewest windows accepted.
    pub min_windows: usize,
    /// Least angle turned about each axis over the windows used, rad: below it that axis's
    /// scale is refused as unobserved.
    pub min_turn_rad: f64,
    /// Cauchy scale of a window's whitened squared residual (four degrees of freedom).
    pub robust_scale: f64,
    /// Gauss–Newton iterations at most.
    pub max_iterations: usize,
    /// Fit the gyro's six cross-axis terms too (all nine entries of `M`). Off: only the
    /// per-axis scales, the terms a hand-held recording observes most surely, and an
    /// under-turned axis is held at 1 rather than refused.
    pub cross_axis: bool,
    /// Without [`Self::cross_axis`]: an axis's scale whose σ is above this (dimensionless) is
    /// held at 1. A consumer gyro's scale error is up to ±3 % (the MPU-6050's datasheet), so an
    /// estimate less certain than a third of that is held rather than applied.
    pub max_scale_sigma: f64,
    /// Without [`Self::cross_axis`], with several recordings: an axis whose recordings' own
    /// scale estimates disagree beyond their σ — χ² about their weighted mean above this many
    /// standard deviations of its distribution (Wilson–Hilferty's normal approximation) — is
    /// held at 1. 2.33 is the one-sided 1 % level, chosen before looking at any recording;
    /// infinity never holds.
    pub max_disagreement_z: f64,
}

impl Default for RecordingCalibOptions {
    fn default() -> Self {
        Self {
            window_secs: 2.0,
            endpoint_secs: 0.05,
            accel_norm_tolerance: 0.05,
            mag_norm_tolerance: 0.05,
            min_windows: 30,
            min_turn_rad: 4.0 * std::f64::consts::PI,
            robust_scale: 16.0,
            max_iterations: 30,
            cross_axis: false,
            max_scale_sigma: 0.01,
            max_disagreement_z: 2.33,
        }
    }
}

/// Why a recording calibration could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RecordingCalibError {
    /// A sensor the method needs is missing from every recording.
    #[error(
        "the recording has no {sensor} readings (the recording method needs gyroscope, accelerometer and magnetometer)"
    )]
    MissingSensor {
        /// `"gyroscope"`, `"accelerometer"` or `"magnetometer"`.
        sensor: &'static str,
    },
    /// Too few windows passed the checks.
    #[error(
        "{found} usable windows of {window_secs} s, at least {needed} are needed: record longer, with the board turning"
    )]
    TooFewWindows {
        /// Windows used.
        found: usize,
        /// Windows needed.
        needed: usize,
        /// Their length, s.
        window_secs: f64,
    },
    /// The board did not turn enough about an axis.
    #[error(
        "the board turned only {turned_deg:.0}° about its {axis} axis in the usable windows (at \
         least {needed_deg:.0}° needed): its gyro scale is not observed"
    )]
    Unobserved {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// Angle turned, degrees.
        turned_deg: f64,
        /// Angle needed, degrees.
        needed_deg: f64,
    },
    /// Every axis's scale was held (not turned enough, or too uncertain).
    #[error("no gyro axis is observed: x {x}; y {y}; z {z}")]
    NoAxisObserved {
        /// Why x was held.
        x: GyroAxisFit,
        /// Why y was held.
        y: GyroAxisFit,
        /// Why z was held.
        z: GyroAxisFit,
    },
    /// An option is out of range.
    #[error("option {name} = {value} is out of range")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The fit did not give finite parameters.
    #[error("the gyroscope fit did not converge")]
    NotConverged,
}

/// How one gyro axis's scale came out of [`calibrate_gyro_from_recordings`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GyroAxisFit {
    /// Fitted.
    Fitted,
    /// Held at 1: the board did not turn enough about the axis in the usable windows.
    NotTurned {
        /// Angle turned about it, degrees.
        turned_deg: f64,
        /// Angle needed, degrees.
        needed_deg: f64,
    },
    /// Held at 1: the recordings' own estimates disagree beyond their σ (see
    /// [`RecordingCalibOptions::max_disagreement_z`]).
    Disagree {
        /// χ²/dof of their estimates about the weighted mean.
        chi2_per_dof: f64,
        /// Its degrees of freedom (recordings observing the axis, less one).
        dof: usize,
    },
    /// Held at 1: the fitted scale's σ (with several recordings, times the square root of
    /// their χ²/dof where that is above 1) is above
    /// [`RecordingCalibOptions::max_scale_sigma`].
    Uncertain {
        /// The scale's σ when fitted (dimensionless).
        sigma: f64,
        /// The most accepted.
        max_sigma: f64,
        /// χ²/dof of the recordings' own estimates (NaN with fewer than two).
        chi2_per_dof: f64,
    },
}

impl GyroAxisFit {
    /// Whether the axis's scale was fitted.
    #[must_use]
    pub fn fitted(self) -> bool {
        matches!(self, Self::Fitted)
    }
}

impl std::fmt::Display for GyroAxisFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Self::Fitted => write!(f, "fitted"),
            Self::NotTurned {
                turned_deg,
                needed_deg,
            } => write!(
                f,
                "held at 1: turned only {turned_deg:.0}° about it in the usable windows (at least \
                 {needed_deg:.0}° needed)"
            ),
            Self::Disagree { chi2_per_dof, dof } => write!(
                f,
                "held at 1: the recordings disagree beyond their σ (χ²/dof {chi2_per_dof:.1} over \
                 {dof} degrees of freedom)"
            ),
            Self::Uncertain {
                sigma,
                max_sigma,
                chi2_per_dof,
            } => {
                write!(
                    f,
                    "held at 1: its σ {:.2} % is above {:.2} %",
                    sigma * 100.0,
                    max_sigma * 100.0
                )?;
                if chi2_per_dof > 1.0 {
                    write!(
                        f,
                        " (the recordings disagree: χ²/dof {chi2_per_dof:.1} of their own estimates)"
                    )?;
                }
                Ok(())
            }
        }
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// A converged fit over some windows.
struct Fit {
    p: DVector<f64>,
    covariance: DMatrix<f64>,
    weights: Vec<f64>,
    pass: Pass,
    /// Angle turned about each axis in the windows the robust fit kept, rad.
    turned: Vector3<f64>,
}

impl Fit {
    fn sigma(&self, i: usize) -> f64 {
        self.covariance[(i, i)].max(0.0).sqrt()
    }
}

/// The gyro calibration of one or several 9D recordings of the same IMU (see the module docs).
/// Returned as an [`ImuCalibration`] with [`ImuCalibMethod::Recording`]: the accelerometer part
/// is the identity with NaN standard deviations (not estimated), the still intervals empty.
///
/// Without [`RecordingCalibOptions::cross_axis`] only what the recordings observe is fitted:
/// each axis's scale (the diagonal of `gyro_matrix`) where the board turned enough about it and
/// the estimate's σ is within [`RecordingCalibOptions::max_scale_sigma`], each recording's
/// bias; the rest is held at the identity, with the reason in
/// [`ImuCalibMethod::Recording`]'s `axes`. With several recordings each is also fitted alone:
/// where their estimates disagree beyond their σ (χ²/dof above 1), the pooled σ is widened by
/// the square root of the χ²/dof before that check.
pub fn calibrate_gyro_from_recordings(
    recordings: &[&[ImuSample]],
    options: &RecordingCalibOptions,
) -> Result<ImuCalibration, RecordingCalibError> {
    check_options(options)?;
    let all = || recordings.iter().flat_map(|r| r.iter());
    for (sensor, present) in [
        ("gyroscope", all().any(|s| s.gyro_rad_per_s.is_some())),
        ("accelerometer", all().any(|s| s.accel_m_per_s2.is_some())),
        ("magnetometer", all().any(|s| s.mag_ut.is_some())),
    ] {
        if !present {
            return Err(RecordingCalibError::MissingSensor { sensor });
        }
    }
    let mut windows = Vec::new();
    let mut rate = f64::NAN;
    for (index, samples) in recordings.iter().enumerate() {
        let Some(r) = super::rate_hz(samples) else {
            continue;
        };
        if rate.is_nan() {
            rate = r;
        }
        windows.extend(recording_windows(index, samples, r, options));
    }
    let needed = options.min_windows.max(4);
    if windows.len() < needed {
        return Err(RecordingCalibError::TooFewWindows {
            found: windows.len(),
            needed,
            window_secs: options.window_secs,
        });
    }
    let n_rec = recordings.len();
    let (mut fit, mut axes) = fit_observed(recordings, &windows, [None; 3], options)?;
    let mut chi2 = [f64::NAN; 3];
    let mut dofs = [0; 3];
    if !options.cross_axis {
        if n_rec > 1 {
            let (c, dof) = recordings_chi2(recordings, &windows, needed, options);
            chi2 = c;
            dofs = dof;
        }
        let mut held = axes.map(|a| (!a.fitted()).then_some(a));
        let mut changed = false;
        for axis in 0..3 {
            if held[axis].is_some() {
                continue;
            }
            if dofs[axis] > 0 && chi2_z(chi2[axis], dofs[axis]) > options.max_disagreement_z {
                held[axis] = Some(GyroAxisFit::Disagree {
                    chi2_per_dof: chi2[axis],
                    dof: dofs[axis],
                });
                changed = true;
                continue;
            }
            let sigma = fit.sigma(4 * axis) * chi2[axis].max(1.0).sqrt();
            if sigma.is_nan() || sigma > options.max_scale_sigma {
                held[axis] = Some(GyroAxisFit::Uncertain {
                    sigma,
                    max_sigma: options.max_scale_sigma,
                    chi2_per_dof: chi2[axis],
                });
                changed = true;
            }
        }
        if changed {
            (fit, axes) = fit_observed(recordings, &windows, held, options)?;
        }
    }
    if !axes.iter().any(|a| a.fitted()) {
        let [x, y, z] = axes;
        return Err(RecordingCalibError::NoAxisObserved { x, y, z });
    }
    let p = &fit.p;
    let covariance = &fit.covariance;
    let gyro_matrix = Matrix3::from_fn(|i, j| p[3 * i + j]);
    // The reported bias: the recordings' biases weighted by their windows, with the variance
    // of that combination.
    let counts: Vec<f64> = (0..n_rec)
        .map(|r| windows.iter().filter(|w| w.recording == r).count() as f64)
        .collect();
    let total: f64 = counts.iter().sum();
    let mut bias = Vector3::zeros();
    let mut bias_sigma = Vector3::zeros();
    for axis in 0..3 {
        let mut var = 0.0;
        for (a, ca) in counts.iter().enumerate() {
            bias[axis] += ca / total * p[9 + 3 * a + axis];
            for (b, cb) in counts.iter().enumerate() {
                var += ca * cb / (total * total) * covariance[(9 + 3 * a + axis, 9 + 3 * b + axis)];
            }
        }
        bias_sigma[axis] = var.max(0.0).sqrt();
    }
    // γ angles as the guided fit orders them: entries (0,1), (0,2), (1,0), (1,2), (2,0), (2,1),
    // each divided by its column's scale; NaN where not fitted.
    let off = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
    let misalignment = off.map(|(i, j)| {
        if options.cross_axis {
            fit.sigma(3 * i + j) / gyro_matrix[(j, j)].abs()
        } else {
            f64::NAN
        }
    });
    let scale_sigma = Vector3::from_fn(|i, _| {
        if axes[i].fitted() {
            fit.sigma(4 * i) * chi2[i].max(1.0).sqrt()
        } else {
            f64::NAN
        }
    });
    let weights = &fit.weights;
    let kept: Vec<usize> = (0..windows.len()).filter(|&k| weights[k] > 0.5).collect();
    let rms = (kept
        .iter()
        .map(|&k| fit.pass.residuals[k].0.norm_squared())
        .sum::<f64>()
        / kept.len().max(1) as f64)
        .sqrt();
    Ok(ImuCalibration {
        method: ImuCalibMethod::Recording {
            windows: windows.len(),
            windows_used: kept.len(),
            cross_axis: options.cross_axis,
            axes,
            recordings_chi2_per_dof: chi2,
        },
        gyro_bias_rad_per_s: bias,
        gyro_bias_sigma_rad_per_s: bias_sigma,
        gyro_matrix,
        gyro_scale_sigma: scale_sigma,
        gyro_misalignment_sigma_rad: misalignment,
        accel_bias_m_per_s2: Vector3::zeros(),
        accel_bias_sigma_m_per_s2: Vector3::repeat(f64::NAN),
        accel_matrix: Matrix3::identity(),
        accel_scale_sigma: Vector3::repeat(f64::NAN),
        accel_misalignment_sigma_rad: [f64::NAN; 3],
        still_intervals: Vec::new(),
        turned_rad: fit.turned,
        accel_rms_residual: f64::NAN,
        gyro_rms_residual_rad: rms,
        noise: NoiseEstimate {
            gyro_noise_density_rad_per_s_sqrt_hz: f64::NAN,
            accel_noise_density_m_per_s2_sqrt_hz: f64::NAN,
            gyro_bias_walk_rad_per_s_sqrt_s: f64::NAN,
            rate_hz: rate,
        },
    })
}

/// Per axis, χ²/dof of the recordings' own scale estimates (each recording fitted alone, where
/// it has enough windows and observes the axis) about their weighted mean; NaN with fewer
/// than two; and its degrees of freedom.
fn recordings_chi2(
    recordings: &[&[ImuSample]],
    windows: &[Window],
    needed: usize,
    options: &RecordingCalibOptions,
) -> ([f64; 3], [usize; 3]) {
    let mut estimates: [Vec<(f64, f64)>; 3] = Default::default();
    for (r, samples) in recordings.iter().enumerate() {
        let own: Vec<Window> = windows
            .iter()
            .filter(|w| w.recording == r)
            .map(|w| Window {
                recording: 0,
                ..w.clone()
            })
            .collect();
        if own.len() < needed {
            continue;
        }
        let Ok((fit, axes)) = fit_observed(&[samples], &own, [None; 3], options) else {
            continue;
        };
        for (axis, list) in estimates.iter_mut().enumerate() {
            let sigma = fit.sigma(4 * axis);
            if axes[axis].fitted() && sigma > 0.0 && sigma.is_finite() {
                list.push((fit.p[4 * axis], sigma));
            }
        }
    }
    let dofs = [0, 1, 2].map(|a| estimates[a].len().saturating_sub(1));
    let chi2 = estimates.map(|list| {
        if list.len() < 2 {
            return f64::NAN;
        }
        let w: f64 = list.iter().map(|(_, s)| s.powi(-2)).sum();
        let mean = list.iter().map(|(v, s)| v / (s * s)).sum::<f64>() / w;
        list.iter()
            .map(|(v, s)| ((v - mean) / s).powi(2))
            .sum::<f64>()
            / (list.len() - 1) as f64
    });
    (chi2, dofs)
}

/// How many standard deviations `chi2_per_dof` over `dof` degrees of freedom lies above its
/// mean: Wilson and Hilferty's cube-root transform of χ² to a standard normal.
fn chi2_z(chi2_per_dof: f64, dof: usize) -> f64 {
    let v = 2.0 / (9.0 * dof as f64);
    (chi2_per_dof.cbrt() - (1.0 - v)) / v.sqrt()
}

/// The fit over `windows` with the axes in `held` held at 1, and every further axis whose
/// scale the kept windows do not turn enough held too (refitted without it); with
/// [`RecordingCalibOptions::cross_axis`] an under-turned axis is refused instead.
fn fit_observed(
    recordings: &[&[ImuSample]],
    windows: &[Window],
    mut held: [Option<GyroAxisFit>; 3],
    options: &RecordingCalibOptions,
) -> Result<(Fit, [GyroAxisFit; 3]), RecordingCalibError> {
    loop {
        let n = 9 + 3 * recordings.len();
        let free: Vec<bool> = (0..n)
            .map(|i| {
                if i >= 9 {
                    true
                } else if i % 4 == 0 {
                    held[i / 4].is_none()
                } else {
                    options.cross_axis
                }
            })
            .collect();
        let fit = fit_windows(recordings, windows, &free, options)?;
        let mut changed = false;
        for (axis, name) in AXES.into_iter().enumerate() {
            let turned = fit.turned[axis];
            if held[axis].is_some() || turned >= options.min_turn_rad {
                continue;
            }
            // NaN (no turn integrated) is unobserved too.
            let (turned_deg, needed_deg) = (turned.to_degrees(), options.min_turn_rad.to_degrees());
            if options.cross_axis {
                return Err(RecordingCalibError::Unobserved {
                    axis: name,
                    turned_deg,
                    needed_deg,
                });
            }
            held[axis] = Some(GyroAxisFit::NotTurned {
                turned_deg,
                needed_deg,
            });
            changed = true;
        }
        if !changed || held.iter().all(Option::is_some) {
            return Ok((fit, held.map(|h| h.unwrap_or(GyroAxisFit::Fitted))));
        }
    }
}

/// Gauss–Newton with a Cauchy weight per window over the `free` parameters (`M` row-major,
/// then each recording's bias); the others stay at the identity's values.
fn fit_windows(
    recordings: &[&[ImuSample]],
    windows: &[Window],
    free: &[bool],
    options: &RecordingCalibOptions,
) -> Result<Fit, RecordingCalibError> {
    let n = free.len();
    let mut p = DVector::zeros(n);
    for i in 0..3 {
        p[4 * i] = 1.0;
    }
    let n_free = free.iter().filter(|&&f| f).count();
    let mut weights = vec![1.0; windows.len()];
    let mut hessian = DMatrix::zeros(n, n);
    let mut chi2_factor = 1.0;
    let mut pass = evaluate(recordings, windows, &p);
    for iteration in 0..options.max_iterations {
        let scales = robust_scales(&pass.residuals);
        for (w, (rg, rm)) in weights.iter_mut().zip(&pass.residuals) {
            let c = rg.norm_squared() / scales.0 + rm.norm_squared() / scales.1;
            *w = 1.0 / (1.0 + c / options.robust_scale);
        }
        let (h, g, wc) = normal_equations(&pass, &weights, scales, free);
        hessian = h;
        let dof = (4 * windows.len()).saturating_sub(n_free).max(1) as f64;
        chi2_factor = wc / dof;
        let mut damped = hessian.clone();
        for i in 0..n {
            damped[(i, i)] += 1e-9 * hessian[(i, i)].abs().max(1e-12);
        }
        let Some(step) = damped.lu().solve(&(-&g)) else {
            return Err(RecordingCalibError::NotConverged);
        };
        if !step.iter().all(|v| v.is_finite()) {
            return Err(RecordingCalibError::NotConverged);
        }
        // The Cauchy cost at fixed scales must fall: else the step is halved (the turn is far
        // from linear in the parameters when the start is far from the answer).
        let cost_now = robust_cost(&pass, scales, options.robust_scale);
        let mut step = step;
        let mut accepted = None;
        for _ in 0..12 {
            let candidate = &p + &step;
            let trial = evaluate(recordings, windows, &candidate);
            if robust_cost(&trial, scales, options.robust_scale) <= cost_now {
                accepted = Some((candidate, trial));
                break;
            }
            step *= 0.5;
        }
        let Some((candidate, trial)) = accepted else {
            break;
        };
        p = candidate;
        pass = trial;
        if iteration >= 2 && step.norm() < 1e-8 {
            break;
        }
    }
    if !p.iter().all(|v| v.is_finite()) {
        return Err(RecordingCalibError::NotConverged);
    }
    let turned = pass
        .turned
        .iter()
        .zip(&weights)
        .filter(|&(_, &w)| w > 0.5)
        .fold(Vector3::zeros(), |acc, (t, _)| acc + t);
    let mut covariance = hessian
        .try_inverse()
        .map(|c| c * chi2_factor.max(f64::MIN_POSITIVE))
        .ok_or(RecordingCalibError::NotConverged)?;
    for (i, &f) in free.iter().enumerate() {
        if !f {
            covariance[(i, i)] = 0.0;
        }
    }
    Ok(Fit {
        p,
        covariance,
        weights,
        pass,
        turned,
    })
}

fn check_options(o: &RecordingCalibOptions) -> Result<(), RecordingCalibError> {
    let checks = [
        ("window_secs", o.window_secs, 0.0),
        ("endpoint_secs", o.endpoint_secs, -f64::MIN_POSITIVE),
        ("accel_norm_tolerance", o.accel_norm_tolerance, 0.0),
        ("mag_norm_tolerance", o.mag_norm_tolerance, 0.0),
        ("min_turn_rad", o.min_turn_rad, -f64::MIN_POSITIVE),
        ("robust_scale", o.robust_scale, 0.0),
        ("max_scale_sigma", o.max_scale_sigma, 0.0),
    ];
    for (name, value, above) in checks {
        if !(value.is_finite() && value > above) {
            return Err(RecordingCalibError::InvalidOption { name, value });
        }
    }
    if o.max_disagreement_z.is_nan() {
        return Err(RecordingCalibError::InvalidOption {
            name: "max_disagreement_z",
            value: o.max_disagreement_z,
        });
    }
    if o.max_iterations == 0 {
        return Err(RecordingCalibError::InvalidOption {
            name: "max_iterations",
            value: 0.0,
        });
    }
    Ok(())
}
