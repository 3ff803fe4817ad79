//! Geometric refinement: iteratively reweighted Levenberg–Marquardt on the radial residual,
//! parameter covariance, and the joint magnetometer + accelerometer fit.
//!
//! Parameters: `hard_iron` (3) and a symmetric matrix `W = soft_iron / B` (1, 3 or 6 free
//! entries for the 4-, 7- and 10-element models), so that the radial residual of reading `i` is
//! `r_i = |W·(m_i − hard_iron)| − 1` (a fraction of `B`); `B = det(W)^(−1/3)` and the
//! determinant-1 soft iron is `B·W`. The joint fit adds `s = sin(inclination)` and, for each
//! reading with an accelerometer sample, the residual `a_i = d̂_i · û_i − s`, where
//! `d̂_i = −accel_i/|accel_i|` is the unit "down" vector and `û_i` the unit calibrated field.
//!
//! Each residual is divided by its first-order noise gain for isotropic noise on the raw
//! reading (the Sampson distance): `g_i = |W·û_i|` for `r_i`, `|W·(I − û_iû_iᵀ)·d̂_i| / |u_i|`
//! for `a_i`, differentiated exactly. Without it the minimum moves by O(σ²) toward soft irons
//! that shrink the calibrated noise along the covered directions, which partial coverage
//! amplifies into large errors: on recordings tilted within ±20° at 67° inclination with noise
//! 2 % of B the joint fit's hard-iron error is 0.56 % of B with it and 9.7 % without (3,000
//! readings), the plain refinement's 15 % and 278 % (600 readings; `RESULTS.md`, "Why the
//! residuals are Sampson-weighted").

mod problem;
mod solve;

use super::{CalibError, FitModel, MagCalibration, check_paired, fit_four, fit_ten};
use nalgebra::{DMatrix, Vector3};
use problem::{Problem, Shape, params_from};
use solve::{Solved, solve, to_calibration};

/// The weight function of the robust refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RobustLoss {
    /// Plain least squares (every reading weight 1).
    None,
    /// Huber: weight 1 up to `k·σ`, then `k·σ/|r|` (`k` in units of the robust scale σ; 1.345
    /// is the usual choice).
    Huber {
        /// Threshold in robust standard deviations.
        k: f64,
    },
    /// Tukey's biweight: `(1 − (r/(c·σ))²)²` inside `c·σ`, 0 outside (`c` = 4.685 usual).
    Tukey {
        /// Threshold in robust standard deviations.
        c: f64,
    },
}

/// Options of [`refine`] and [`fit_joint`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustOptions {
    /// The weight function. Default Huber with `k = 1.345`.
    pub loss: RobustLoss,
    /// Maximum Levenberg–Marquardt iterations (each re-computes the weights). Default 50; 0
    /// keeps the initial calibration and only computes its uncertainty.
    pub max_iterations: usize,
    /// Relative weight of the inclination residuals in [`fit_joint`] (dimensionless). The two
    /// residual groups are first weighted by the inverse of their robust variance (1.4826·MAD)²,
    /// re-estimated every iteration; this factor multiplies the inclination group's weights
    /// after that. Default 1.
    pub inclination_weight: f64,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            loss: RobustLoss::Huber { k: 1.345 },
            max_iterations: 50,
            inclination_weight: 1.0,
        }
    }
}

/// Standard deviations of the fitted parameters from the Jacobian at the solution,
/// `cov = σ²·(JᵀWJ)⁻¹` with `σ² = Σ wᵢ rᵢ² / (N − p)`; a local, Gaussian-noise estimate that
/// says how well the readings pin the calibration down (large along directions the readings did
/// not cover).
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// One standard deviation of each hard-iron component (raw units).
    pub hard_iron_sigma: Vector3<f64>,
    /// One standard deviation of the fitted field strength `B` (raw units).
    pub field_strength_sigma: f64,
    /// Weighted RMS of the radial residuals `|m_cal| − B` (raw units).
    pub residual_rms: f64,
    /// Covariance of the parameter vector `[hard_iron (raw units), W entries (1/raw units)]`
    /// (`W = soft_iron/B`; entries `w` for 4, `w_xx, w_yy, w_zz` for 7,
    /// `w_xx, w_xy, w_xz, w_yy, w_yz, w_zz` for 10 elements; the joint fit appends
    /// `sin(inclination)`).
    pub covariance: DMatrix<f64>,
}

/// Result of [`refine`].
#[derive(Clone, Debug, PartialEq)]
pub struct RobustFit {
    /// The refined calibration `m_cal = soft_iron · (m_raw − hard_iron)`.
    pub calibration: MagCalibration,
    /// Final weight of each reading, in `[0, 1]` (same order as the input).
    pub weights: Vec<f64>,
    /// Indices of readings with final weight below 0.5 (treated as disturbed).
    pub outliers: Vec<usize>,
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
    /// Parameter uncertainty.
    pub uncertainty: Uncertainty,
}

/// Result of [`fit_joint`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointFit {
    /// The calibration `m_cal = soft_iron · (m_raw − hard_iron)` (model [`FitModel::Joint`]).
    pub calibration: MagCalibration,
    /// Fitted inclination (dip) of the field below the horizontal, radians, positive down.
    pub inclination_rad: f64,
    /// One standard deviation of the inclination, radians.
    pub inclination_sigma_rad: f64,
    /// Final weight of each reading's radial residual (input order).
    pub weights: Vec<f64>,
    /// Levenberg–Marquardt iterations used.
    pub iterations: usize,
    /// Parameter uncertainty.
    pub uncertainty: Uncertainty,
}

fn check_finite(points: &[Vector3<f64>]) -> Result<(), CalibError> {
    if let Some(index) = points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(CalibError::NonFinite { index });
    }
    Ok(())
}

/// Robust geometric refinement of an initial calibration of the same readings, keeping its
/// model's shape (4: sphere, 7: diagonal, 10/ellipsoid/joint: full symmetric soft iron).
/// Returns `m_cal = soft_iron · (m_raw − hard_iron)` with a determinant-1 soft iron and the
/// fitted `B` (rescale with [`MagCalibration::with_field_strength`] for a known field).
///
/// Above 8,192 readings the iterations use 4,096 evenly spaced ones (every k-th) and the
/// uncertainty is theirs; the weights, outliers and fit error still cover every reading.
pub fn refine(
    points: &[Vector3<f64>],
    initial: &MagCalibration,
    opts: &RobustOptions,
) -> Result<RobustFit, CalibError> {
    check_finite(points)?;
    let shape = Shape::of(initial.model);
    let needed = 3 + shape.count() + 1;
    if points.len() < needed {
        return Err(CalibError::TooFewPoints {
            model: "refinement",
            needed,
            got: points.len(),
        });
    }
    let p0 = params_from(shape, initial);
    if p0.iter().any(|v| !v.is_finite()) {
        return Err(CalibError::InvalidOption {
            name: "initial calibration",
            value: f64::NAN,
            expected: "finite values",
        });
    }
    let problem = Problem {
        shape,
        mag: points,
        down: None,
        sampson: true,
    };
    let solved = solve(&problem, p0, opts)?;
    let (calibration, uncertainty) = to_calibration(shape, initial.model, &solved, points)?;
    let outliers = solved
        .weights
        .iter()
        .enumerate()
        .filter(|(_, w)| **w < 0.5)
        .map(|(i, _)| i)
        .collect();
    Ok(RobustFit {
        calibration,
        weights: solved.weights,
        outliers,
        iterations: solved.iterations,
        uncertainty,
    })
}

/// Joint magnetometer + accelerometer fit: full symmetric soft iron, hard iron, `B` and the
/// inclination, minimising the radial residuals `|m_cal|/B − 1` and the inclination residuals
/// `d̂·m̂_cal − sin(inclination)` together (`d̂ = −accel/|accel|`, the unit down vector; the
/// accelerometer reads specific force, +1 g up at rest). `mag[i]` and `accel[i]` must be taken
/// at the same time; readings while the board accelerates should be left out by the caller
/// (or are down-weighted by the robust loss). Accelerometer units do not matter.
///
/// Starts from both the 10-element and the 4-element fit and keeps the better solution; returns
/// `m_cal = soft_iron · (m_raw − hard_iron)` with `soft_iron` of determinant 1. Large inputs are
/// iterated on a subset as in [`refine`].
pub fn fit_joint(
    mag: &[Vector3<f64>],
    accel: &[Vector3<f64>],
    opts: &RobustOptions,
) -> Result<JointFit, CalibError> {
    check_paired(mag, accel)?;
    check_finite(mag)?;
    check_finite(accel)?;
    if !(opts.inclination_weight.is_finite() && opts.inclination_weight >= 0.0) {
        return Err(CalibError::InvalidOption {
            name: "inclination_weight",
            value: opts.inclination_weight,
            expected: "a finite value ≥ 0",
        });
    }
    let mut down = Vec::with_capacity(accel.len());
    for (index, a) in accel.iter().enumerate() {
        let n = a.norm();
        if !(n > 0.0 && n.is_finite()) {
            return Err(CalibError::NonFinite { index });
        }
        down.push(-a / n);
    }
    if mag.len() < 12 {
        return Err(CalibError::TooFewPoints {
            model: "joint",
            needed: 12,
            got: mag.len(),
        });
    }
    let mut starts = Vec::new();
    let mut first_err = None;
    for f in [fit_ten as fn(&[Vector3<f64>]) -> _, fit_four] {
        match f(mag) {
            Ok(c) => starts.push(c),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    if starts.is_empty() {
        return Err(first_err.unwrap_or(CalibError::Numerical {
            stage: "joint fit start",
        }));
    }
    let problem = Problem {
        shape: Shape::Full,
        mag,
        down: Some(&down),
        sampson: true,
    };
    let mut best: Option<Solved> = None;
    for start in &starts {
        let mut p0 = params_from(Shape::Full, start);
        let cal_start = start;
        let mean_dot = mag
            .iter()
            .zip(&down)
            .map(|(m, g)| g.dot(&cal_start.apply(m).normalize()))
            .filter(|v| v.is_finite())
            .sum::<f64>()
            / mag.len() as f64;
        p0.push(mean_dot.clamp(-1.0, 1.0));
        if let Ok(s) = solve(&problem, p0, opts)
            && best.as_ref().is_none_or(|b| s.cost < b.cost)
        {
            best = Some(s);
        }
    }
    let solved = best.ok_or(CalibError::Numerical {
        stage: "joint fit did not converge",
    })?;
    let (calibration, uncertainty) = to_calibration(Shape::Full, FitModel::Joint, &solved, mag)?;
    let s = solved.p[9].clamp(-1.0, 1.0);
    let inclination_rad = s.asin();
    let s_sigma = solved.cov[(9, 9)].max(0.0).sqrt();
    let cos = (1.0 - s * s).max(1e-12).sqrt();
    Ok(JointFit {
        calibration,
        inclination_rad,
        inclination_sigma_rad: s_sigma / cos,
        weights: solved.weights[..mag.len()].to_vec(),
        iterations: solved.iterations,
        uncertainty,
    })
}
