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
//! amplifies into large errors: on ±20° tilt sessions at 67° inclination with noise 2 % of B
//! (600 readings) the joint fit's hard-iron error dropped from ≈ 10 % to ≈ 1 % of B, and the
//! plain refinement's from ≈ 280 % to ≈ 15 % (see `RESULTS.md`).

use super::algebraic::sqrtm_spd;
use super::{CalibError, FitModel, MagCalibration, fit_four, fit_ten};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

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

#[derive(Clone, Copy, PartialEq, Eq)]
enum Shape {
    Sphere,
    Diagonal,
    Full,
}

impl Shape {
    fn of(model: FitModel) -> Self {
        match model {
            FitModel::Four => Self::Sphere,
            FitModel::Seven => Self::Diagonal,
            _ => Self::Full,
        }
    }
    fn count(self) -> usize {
        match self {
            Self::Sphere => 1,
            Self::Diagonal => 3,
            Self::Full => 6,
        }
    }
}

fn w_from(shape: Shape, p: &[f64]) -> Matrix3<f64> {
    match shape {
        Shape::Sphere => Matrix3::identity() * p[3],
        Shape::Diagonal => Matrix3::from_diagonal(&Vector3::new(p[3], p[4], p[5])),
        Shape::Full => Matrix3::new(p[3], p[4], p[5], p[4], p[6], p[7], p[5], p[7], p[8]),
    }
}

fn params_from(shape: Shape, cal: &MagCalibration) -> Vec<f64> {
    let w = cal.soft_iron / cal.field_strength;
    let h = cal.hard_iron;
    let mut p = vec![h.x, h.y, h.z];
    match shape {
        Shape::Sphere => p.push(w.trace() / 3.0),
        Shape::Diagonal => p.extend([w[(0, 0)], w[(1, 1)], w[(2, 2)]]),
        Shape::Full => p.extend([
            w[(0, 0)],
            0.5 * (w[(0, 1)] + w[(1, 0)]),
            0.5 * (w[(0, 2)] + w[(2, 0)]),
            w[(1, 1)],
            0.5 * (w[(1, 2)] + w[(2, 1)]),
            w[(2, 2)],
        ]),
    }
    p
}

/// Fills the Jacobian row of a residual `f(u)` with `q = ∂f/∂u`, `u = W·d`, `d = m − h`.
fn jac_row(shape: Shape, w: &Matrix3<f64>, q: &Vector3<f64>, d: &Vector3<f64>, row: &mut [f64]) {
    let dh = -(w * q);
    row[0] = dh.x;
    row[1] = dh.y;
    row[2] = dh.z;
    match shape {
        Shape::Sphere => row[3] = q.dot(d),
        Shape::Diagonal => {
            row[3] = q.x * d.x;
            row[4] = q.y * d.y;
            row[5] = q.z * d.z;
        }
        Shape::Full => {
            row[3] = q.x * d.x;
            row[4] = q.x * d.y + q.y * d.x;
            row[5] = q.x * d.z + q.z * d.x;
            row[6] = q.y * d.y;
            row[7] = q.y * d.z + q.z * d.y;
            row[8] = q.z * d.z;
        }
    }
}

/// Smallest inclination-residual gain, as a fraction of the radial gain (readings whose field
/// is nearly parallel to gravity carry almost no inclination information; without a floor
/// their residuals would be divided by almost zero).
const INCLINATION_GAIN_FLOOR: f64 = 0.05;

/// Noise gain of the inclination residual `d̂·û − s` for isotropic raw noise,
/// `g₂ = |W·(I − ûûᵀ)·d̂| / |u|` (floored at [`INCLINATION_GAIN_FLOOR`]` · g_radial`), and its
/// gradient (zero where floored).
#[expect(
    clippy::too_many_arguments,
    reason = "the reading's intermediate terms, shared with the radial residual's computation"
)]
fn inclination_gain(
    shape: Shape,
    w: &Matrix3<f64>,
    d: &Vector3<f64>,
    uh: &Vector3<f64>,
    n: f64,
    down: &Vector3<f64>,
    g_radial: f64,
    grad: Option<(&mut [f64], &mut [f64])>,
) -> f64 {
    let t = down - uh * uh.dot(down);
    let q = w * t;
    let qn = q.norm();
    let g = qn / n;
    let floor = INCLINATION_GAIN_FLOOR * g_radial;
    let Some((grad, tmp)) = grad else {
        return g.max(floor);
    };
    grad.fill(0.0);
    if !(g > floor && g.is_finite()) {
        return floor;
    }
    let qh = q / qn;
    // dg₂ = q̂ᵀ·dW·t/|u| + fᵀ·(dW·d − W·dh), f = −((I − ûûᵀ)·e + |q|·û)/|u|²,
    // e = (û·d̂)·W·q̂ + ((W·q̂)·û)·d̂.
    let c = w * qh;
    let e = c * uh.dot(down) + down * c.dot(uh);
    let pe = e - uh * uh.dot(&e);
    let f = -(pe + uh * qn) / (n * n);
    jac_row(shape, w, &f, d, grad);
    tmp.fill(0.0);
    jac_row(shape, w, &(qh / n), &t, tmp);
    for k in 3..3 + shape.count() {
        grad[k] += tmp[k];
    }
    g
}

/// The least-squares problem: radial residuals for every reading, inclination residuals for the
/// readings with a down vector.
struct Problem<'a> {
    shape: Shape,
    mag: &'a [Vector3<f64>],
    down: Option<&'a [Vector3<f64>]>,
    /// Divide each radial residual by its first-order noise gain `g = |W·û|` (the Sampson
    /// distance: the radial residual's standard deviation for isotropic raw noise is `σ·g`), so
    /// that the fit does not shrink `W` along the covered directions to reduce the calibrated
    /// noise, a bias of order σ² that partial coverage amplifies.
    sampson: bool,
}

/// Noise gain of the radial residual `|W·d| − 1` for isotropic raw noise, `g = |W·û|`, and its
/// gradient with respect to the parameters (in `grad`, same layout as [`jac_row`]).
fn radial_gain(
    shape: Shape,
    w: &Matrix3<f64>,
    d: &Vector3<f64>,
    uh: &Vector3<f64>,
    n: f64,
    grad: &mut [f64],
    tmp: &mut [f64],
) -> f64 {
    let v = w * uh;
    let g = v.norm();
    if !(g > 0.0 && g.is_finite()) {
        grad.fill(0.0);
        return 1.0;
    }
    let a = v / g;
    // dg = aᵀ·dW·û + bᵀ·(dW·d − W·dh), b = (I − ûûᵀ)·W·a / |u|.
    let wa = w * a;
    let b = (wa - uh * uh.dot(&wa)) / n;
    grad.fill(0.0);
    jac_row(shape, w, &b, d, grad);
    tmp.fill(0.0);
    jac_row(shape, w, &a, uh, tmp);
    for k in 3..3 + shape.count() {
        grad[k] += tmp[k];
    }
    g
}

impl Problem<'_> {
    fn param_count(&self) -> usize {
        3 + self.shape.count() + usize::from(self.down.is_some())
    }

    /// Residuals (radial first, then inclination).
    fn residuals(&self, p: &[f64]) -> Vec<f64> {
        let w = w_from(self.shape, p);
        let h = Vector3::new(p[0], p[1], p[2]);
        let mut r = Vec::with_capacity(self.mag.len() * 2);
        for m in self.mag {
            let u = w * (m - h);
            let n = u.norm();
            let g = if self.sampson && n > 0.0 {
                (w * (u / n)).norm()
            } else {
                1.0
            };
            r.push((n - 1.0) / if g > 0.0 && g.is_finite() { g } else { 1.0 });
        }
        if let Some(down) = self.down {
            let s = p[self.param_count() - 1];
            for (m, g) in self.mag.iter().zip(down) {
                let d = m - h;
                let u = w * d;
                let n = u.norm();
                let mut v = if n > 0.0 { g.dot(&u) / n - s } else { 0.0 };
                if self.sampson && n > 0.0 {
                    let uh = u / n;
                    let gr = (w * uh).norm();
                    if gr > 0.0 && gr.is_finite() {
                        v /= inclination_gain(self.shape, &w, &d, &uh, n, g, gr, None);
                    }
                }
                r.push(v);
            }
        }
        r
    }

    /// The weighted cost `Σ wᵢ rᵢ²` alone (the same residuals as [`Self::normal`], which
    /// skips readings with a zero or non-finite calibrated length).
    fn cost(&self, p: &[f64], weights: &[f64]) -> f64 {
        let w = w_from(self.shape, p);
        let h = Vector3::new(p[0], p[1], p[2]);
        let np = self.param_count();
        let n_mag = self.mag.len();
        let mut cost = 0.0;
        for (i, m) in self.mag.iter().enumerate() {
            let d = m - h;
            let u = w * d;
            let n = u.norm();
            if n.is_nan() || n <= 0.0 {
                continue;
            }
            let uh = u / n;
            let mut r = n - 1.0;
            let mut g_radial = 1.0;
            if self.sampson {
                let g = (w * uh).norm();
                if g > 0.0 && g.is_finite() {
                    g_radial = g;
                    r /= g;
                }
            }
            cost += weights[i] * r * r;
            if let Some(down) = self.down {
                let g = down[i];
                let mut r = g.dot(&uh) - p[np - 1];
                if self.sampson {
                    r /= inclination_gain(self.shape, &w, &d, &uh, n, &g, g_radial, None);
                }
                cost += weights[n_mag + i] * r * r;
            }
        }
        cost
    }

    /// Weighted normal equations `JᵀWJ`, `JᵀWr` and the weighted cost.
    fn normal(&self, p: &[f64], weights: &[f64]) -> (DMatrix<f64>, DVector<f64>, f64) {
        let np = self.param_count();
        let w = w_from(self.shape, p);
        let h = Vector3::new(p[0], p[1], p[2]);
        let mut jtj = DMatrix::<f64>::zeros(np, np);
        let mut jtr = DVector::<f64>::zeros(np);
        let mut cost = 0.0;
        let mut row = vec![0.0; np];
        let mut grad = vec![0.0; np];
        let mut tmp = vec![0.0; np];
        let n_mag = self.mag.len();
        let add = |row: &[f64], r: f64, wt: f64, jtj: &mut DMatrix<f64>, jtr: &mut DVector<f64>| {
            for i in 0..np {
                let a = wt * row[i];
                if a == 0.0 {
                    continue;
                }
                jtr[i] += a * r;
                for j in i..np {
                    jtj[(i, j)] += a * row[j];
                }
            }
        };
        for (i, m) in self.mag.iter().enumerate() {
            let d = m - h;
            let u = w * d;
            let n = u.norm();
            if n.is_nan() || n <= 0.0 {
                continue;
            }
            let uh = u / n;
            row.fill(0.0);
            jac_row(self.shape, &w, &uh, &d, &mut row);
            let mut r = n - 1.0;
            let mut g_radial = 1.0;
            if self.sampson {
                let g = radial_gain(self.shape, &w, &d, &uh, n, &mut grad, &mut tmp);
                g_radial = g;
                // d(r/g) = dr/g − r·dg/g².
                for (x, dg) in row.iter_mut().zip(&grad) {
                    *x = *x / g - r * dg / (g * g);
                }
                r /= g;
            }
            cost += weights[i] * r * r;
            add(&row, r, weights[i], &mut jtj, &mut jtr);
            if let Some(down) = self.down {
                let g = down[i];
                let s = p[np - 1];
                let gu = g.dot(&uh);
                let q = (g - uh * gu) / n;
                row.fill(0.0);
                jac_row(self.shape, &w, &q, &d, &mut row);
                row[np - 1] = -1.0;
                let mut r = gu - s;
                if self.sampson {
                    let g2 = inclination_gain(
                        self.shape,
                        &w,
                        &d,
                        &uh,
                        n,
                        &g,
                        g_radial,
                        Some((&mut grad, &mut tmp)),
                    );
                    for (x, dg) in row.iter_mut().zip(&grad) {
                        *x = *x / g2 - r * dg / (g2 * g2);
                    }
                    r /= g2;
                }
                let wt = weights[n_mag + i];
                cost += wt * r * r;
                add(&row, r, wt, &mut jtj, &mut jtr);
            }
        }
        for i in 0..np {
            for j in 0..i {
                jtj[(i, j)] = jtj[(j, i)];
            }
        }
        (jtj, jtr, cost)
    }
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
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

struct Solved {
    p: Vec<f64>,
    weights: Vec<f64>,
    iterations: usize,
    cost: f64,
    cov: DMatrix<f64>,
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

fn solve(problem: &Problem<'_>, p0: Vec<f64>, opts: &RobustOptions) -> Result<Solved, CalibError> {
    check_loss(opts.loss)?;
    let np = problem.param_count();
    let n_mag = problem.mag.len();
    let n_res = n_mag * if problem.down.is_some() { 2 } else { 1 };
    let mut p = p0;
    let mut weights = vec![1.0; n_res];
    let mut mu = 1e-3;
    let mut iterations = 0;
    let update_weights = |p: &[f64], weights: &mut [f64]| {
        let r = problem.residuals(p);
        let norm = n_res > n_mag;
        robust_weights(opts.loss, &r[..n_mag], &mut weights[..n_mag], norm);
        if norm {
            robust_weights(opts.loss, &r[n_mag..], &mut weights[n_mag..], norm);
            let f = opts.inclination_weight * opts.inclination_weight;
            weights[n_mag..].iter_mut().for_each(|w| *w *= f);
        }
    };
    for it in 0..opts.max_iterations {
        iterations = it + 1;
        if it > 0 && (opts.loss != RobustLoss::None || n_res > n_mag) {
            update_weights(&p, &mut weights);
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
    let wsum: f64 = weights.iter().sum();
    let dof = (wsum - np as f64).max(1.0);
    let sigma2 = cost / dof;
    let cov = jtj
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(np, np, f64::INFINITY))
        * sigma2;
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
fn to_calibration(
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
/// `m_cal = soft_iron · (m_raw − hard_iron)` with `soft_iron` of determinant 1.
pub fn fit_joint(
    mag: &[Vector3<f64>],
    accel: &[Vector3<f64>],
    opts: &RobustOptions,
) -> Result<JointFit, CalibError> {
    if mag.len() != accel.len() {
        return Err(CalibError::LengthMismatch {
            what: "magnetometer and accelerometer readings",
            left: mag.len(),
            right: accel.len(),
        });
    }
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
