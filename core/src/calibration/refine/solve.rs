//! Iteratively reweighted Levenberg–Marquardt over a [`Problem`]: robust weights from the
//! residuals' median absolute deviation, damped Gauss–Newton steps, the parameter covariance at
//! the solution, and the calibration (with its uncertainty) the parameters describe.

use super::RobustLoss;
use super::RobustOptions;
use super::Uncertainty;
use super::problem::{Problem, Shape, w_from};
use crate::calibration::algebraic::sqrtm_spd;
use crate::calibration::{CalibError, FitModel, MagCalibration};
use nalgebra::{DMatrix, DVector, Vector3};

/// The median (the mean of the two middle values for an even count), by selection rather than
/// a sort: the same value in linear time, which matters at 100,000 readings re-weighted every
/// iteration.
fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    let (below, &mut upper, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        upper
    } else {
        let lower = below
            .iter()
            .copied()
            .max_by(f64::total_cmp)
            .unwrap_or(upper);
        0.5 * (lower + upper)
    }
}

/// Robust weights of one residual group (scale: 1.4826·MAD about the median).
fn robust_weights(loss: RobustLoss, r: &[f64], out: &mut [f64], normalise: bool) {
    let mut tmp: Vec<f64> = r.to_vec();
    let med = median(&mut tmp);
    let mut dev: Vec<f64> = r.iter().map(|x| (x - med).abs()).collect();
    let sigma = (1.4826 * median(&mut dev)).max(1e-9);
    for (o, x) in out.iter_mut().zip(r) {
        let a = (x / sigma).abs();
        *o = match loss {
            RobustLoss::None => 1.0,
            RobustLoss::Huber { k } => {
                if a <= k {
                    1.0
                } else {
                    k / a
                }
            }
            RobustLoss::Tukey { c } => {
                if a < c {
                    let t = 1.0 - (a / c).powi(2);
                    t * t
                } else {
                    0.0
                }
            }
        };
        if normalise {
            *o /= sigma * sigma;
        }
    }
}

/// The parameters at the solution, the final weights (radial residuals first, then the
/// inclination residuals), the iterations used, the weighted cost and the parameter covariance.
pub(super) struct Solved {
    pub(super) p: Vec<f64>,
    pub(super) weights: Vec<f64>,
    pub(super) iterations: usize,
    pub(super) cost: f64,
    pub(super) cov: DMatrix<f64>,
}

/// The loss's threshold must be a finite positive number of robust standard deviations (a
/// negative one gave negative weights; found by fuzzing).
fn check_loss(loss: RobustLoss) -> Result<(), CalibError> {
    let (name, value) = match loss {
        RobustLoss::None => return Ok(()),
        RobustLoss::Huber { k } => ("huber k", k),
        RobustLoss::Tukey { c } => ("tukey c", c),
    };
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CalibError::InvalidOption {
            name,
            value,
            expected: "a finite value > 0",
        })
    }
}

/// Above twice this many readings the iterations run on this many evenly spaced ones (every
/// k-th, so the subset covers the whole recording and every direction it visited), and the
/// robust weights of all readings are then computed at that solution. Each iteration costs a
/// pass over the readings it uses; on 100,000 readings that made `imulab calibrate` take a
/// third of a second. The reported uncertainty is that of the readings iterated on: 4,096
/// readings pin a calibration down to a few hundredths of the noise, far below the systematic
/// errors of a hand-held session.
pub(super) const REFINED_READINGS_MAX: usize = 4096;

/// Minimises the problem's weighted cost from `p0`.
pub(super) fn solve(
    problem: &Problem<'_>,
    p0: Vec<f64>,
    opts: &RobustOptions,
) -> Result<Solved, CalibError> {
    check_loss(opts.loss)?;
    let n_mag = problem.mag.len();
    if opts.max_iterations == 0 || n_mag <= 2 * REFINED_READINGS_MAX {
        return iterate(problem, p0, opts);
    }
    let stride = n_mag.div_ceil(REFINED_READINGS_MAX);
    let mag: Vec<Vector3<f64>> = problem.mag.iter().step_by(stride).copied().collect();
    let down: Option<Vec<Vector3<f64>>> = problem
        .down
        .map(|d| d.iter().step_by(stride).copied().collect());
    let subset = Problem {
        shape: problem.shape,
        mag: &mag,
        down: down.as_deref(),
        sampson: problem.sampson,
    };
    let mut solved = iterate(&subset, p0, opts)?;
    let n_res = n_mag * if problem.down.is_some() { 2 } else { 1 };
    solved.weights = vec![1.0; n_res];
    if is_reweighted(problem, opts) {
        weights_at(problem, opts, &solved.p, &mut solved.weights);
    }
    Ok(solved)
}

/// Whether the weights change from iteration to iteration: a robust loss, or the joint fit's
/// two residual groups weighted by their robust variances.
fn is_reweighted(problem: &Problem<'_>, opts: &RobustOptions) -> bool {
    opts.loss != RobustLoss::None || problem.down.is_some()
}

/// Robust weights of every residual at `p` (radial, then inclination).
fn weights_at(problem: &Problem<'_>, opts: &RobustOptions, p: &[f64], weights: &mut [f64]) {
    let n_mag = problem.mag.len();
    let r = problem.residuals(p);
    let joint = weights.len() > n_mag;
    robust_weights(opts.loss, &r[..n_mag], &mut weights[..n_mag], joint);
    if joint {
        robust_weights(opts.loss, &r[n_mag..], &mut weights[n_mag..], joint);
        let f = opts.inclination_weight * opts.inclination_weight;
        weights[n_mag..].iter_mut().for_each(|w| *w *= f);
    }
}

/// The parameter covariance `σ²·(JᵀWJ)⁻¹` with `σ² = cost / (Σw − p)`.
fn covariance(jtj: &DMatrix<f64>, cost: f64, weights: &[f64]) -> DMatrix<f64> {
    let np = jtj.nrows();
    let wsum: f64 = weights.iter().sum();
    let dof = (wsum - np as f64).max(1.0);
    jtj.clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(np, np, f64::INFINITY))
        * (cost / dof)
}

/// Iteratively reweighted Levenberg–Marquardt from `p0`, at most `opts.max_iterations` steps,
/// until no step lowers the cost or a step is below 1e-12 of the largest parameter.
fn iterate(
    problem: &Problem<'_>,
    p0: Vec<f64>,
    opts: &RobustOptions,
) -> Result<Solved, CalibError> {
    let np = problem.param_count();
    let n_mag = problem.mag.len();
    let n_res = n_mag * if problem.down.is_some() { 2 } else { 1 };
    let reweighted = is_reweighted(problem, opts);
    let mut p = p0;
    let mut weights = vec![1.0; n_res];
    let mut mu = 1e-3;
    let mut iterations = 0;
    for it in 0..opts.max_iterations {
        iterations = it + 1;
        if it > 0 && reweighted {
            weights_at(problem, opts, &p, &mut weights);
        }
        let (jtj, jtr, cost) = problem.normal(&p, &weights);
        if !cost.is_finite() {
            return Err(CalibError::Numerical {
                stage: "refinement (cost not finite)",
            });
        }
        let mut accepted = false;
        let mut step_norm = 0.0;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for i in 0..np {
                a[(i, i)] += mu * jtj[(i, i)].max(1e-12);
            }
            let Some(chol) = nalgebra::Cholesky::new(a) else {
                mu *= 10.0;
                continue;
            };
            let delta = chol.solve(&(-&jtr));
            let trial: Vec<f64> = p.iter().zip(delta.iter()).map(|(a, b)| a + b).collect();
            let c_trial = problem.cost(&trial, &weights);
            if c_trial.is_finite() && c_trial <= cost {
                let scale = p.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
                step_norm = delta.amax() / scale;
                p = trial;
                mu = (mu / 3.0).max(1e-12);
                accepted = true;
                break;
            }
            mu *= 4.0;
        }
        if !accepted || step_norm < 1e-12 {
            break;
        }
    }
    let (jtj, _, cost) = problem.normal(&p, &weights);
    let cov = covariance(&jtj, cost, &weights);
    if p.iter().any(|v| !v.is_finite()) {
        return Err(CalibError::Numerical {
            stage: "refinement (parameters not finite)",
        });
    }
    Ok(Solved {
        p,
        weights,
        iterations,
        cost,
        cov,
    })
}

/// Turns solved parameters into a calibration and its uncertainty.
pub(super) fn to_calibration(
    shape: Shape,
    model: FitModel,
    solved: &Solved,
    mag: &[Vector3<f64>],
) -> Result<(MagCalibration, Uncertainty), CalibError> {
    let p = &solved.p;
    let w = w_from(shape, p);
    let det = w.determinant();
    if !(det > 0.0 && det.is_finite()) {
        return Err(CalibError::NotEllipsoid {
            model: model.as_str(),
            detail: "refinement left a non-positive-definite soft iron",
        });
    }
    let b = det.powf(-1.0 / 3.0);
    let soft = w * b;
    let soft = (soft + soft.transpose()) * 0.5;
    if sqrtm_spd(&soft).is_none() {
        return Err(CalibError::NotEllipsoid {
            model: model.as_str(),
            detail: "refinement left a non-positive-definite soft iron",
        });
    }
    let hard = Vector3::new(p[0], p[1], p[2]);
    // Weighted NXP-equivalent fit error over the radial residuals.
    let mut num = 0.0;
    let mut den = 0.0;
    let mut radial = 0.0;
    for (m, wt) in mag.iter().zip(&solved.weights) {
        // A reading weighted 0 has no share (0·∞ would make the sum NaN for a huge one).
        if *wt <= 0.0 {
            continue;
        }
        let n2 = (w * (m - hard)).norm_squared();
        num += wt * (n2 - 1.0).powi(2);
        radial += wt * (n2.sqrt() - 1.0).powi(2);
        den += wt;
    }
    let fit_error = 100.0 * (num / den.max(1e-300)).sqrt() / 2.0;
    if !(fit_error.is_finite() && radial.is_finite()) {
        // Readings so far out that their squared residuals overflow (found by fuzzing).
        return Err(CalibError::Numerical {
            stage: "refinement fit error (residuals beyond the range of f64)",
        });
    }
    // dB/dW_param = −B/3 · tr(W⁻¹ ∂W).
    let winv = w.try_inverse().ok_or(CalibError::Numerical {
        stage: "soft-iron inverse",
    })?;
    let np = p.len();
    let mut grad = DVector::<f64>::zeros(np);
    match shape {
        Shape::Sphere => grad[3] = -b / 3.0 * winv.trace(),
        Shape::Diagonal => {
            for k in 0..3 {
                grad[3 + k] = -b / 3.0 * winv[(k, k)];
            }
        }
        Shape::Full => {
            let idx = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
            for (k, (i, j)) in idx.iter().enumerate() {
                let t = if i == j {
                    winv[(*i, *j)]
                } else {
                    2.0 * winv[(*i, *j)]
                };
                grad[3 + k] = -b / 3.0 * t;
            }
        }
    }
    let var_b = (grad.transpose() * &solved.cov * &grad)[(0, 0)];
    let unc = Uncertainty {
        hard_iron_sigma: Vector3::new(
            solved.cov[(0, 0)].max(0.0).sqrt(),
            solved.cov[(1, 1)].max(0.0).sqrt(),
            solved.cov[(2, 2)].max(0.0).sqrt(),
        ),
        field_strength_sigma: var_b.max(0.0).sqrt(),
        residual_rms: (radial / den.max(1e-300)).sqrt() * b,
        covariance: solved.cov.clone(),
    };
    let cal = MagCalibration {
        model,
        hard_iron: hard,
        soft_iron: soft,
        field_strength: b,
        raw_field_strength: b,
        fit_error_percent: fit_error,
        samples_used: mag.len(),
    };
    Ok((cal, unc))
}
