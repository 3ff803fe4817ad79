//! A small dense Levenberg–Marquardt least-squares solver with a central-difference Jacobian,
//! for the IMU calibration's nine-parameter problems (Marquardt's damping `λ·diag(JᵀJ)`).

use nalgebra::{DMatrix, DVector};

/// The solution of [`solve`].
pub struct Solution {
    /// The parameters at the minimum.
    pub params: DVector<f64>,
    /// `JᵀJ` at the minimum (for the covariance `σ²·(JᵀJ)⁻¹`).
    pub jtj: DMatrix<f64>,
    /// The residuals at the minimum.
    pub residuals: DVector<f64>,
}

/// Minimise `|residuals(p)|²` from `p0`; `None` when the residuals are not finite at the start
/// or the parameters it ends with are not.
pub fn solve(
    p0: DVector<f64>,
    residuals: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    max_iterations: usize,
) -> Option<Solution> {
    let mut p = p0;
    let mut r = residuals(&p);
    if !r.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let mut jac = jacobian(residuals, &p, &r);
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for i in 0..a.nrows() {
                a[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(step) = a.lu().solve(&(-&jtr)) else {
                lambda *= 10.0;
                continue;
            };
            let candidate = &p + &step;
            let r_new = residuals(&candidate);
            let cost_new = r_new.norm_squared();
            if cost_new.is_finite() && cost_new < cost {
                let converged = (cost - cost_new) <= 1e-14 * cost.max(1e-300)
                    || step.norm() <= 1e-12 * (1.0 + p.norm());
                p = candidate;
                r = r_new;
                cost = cost_new;
                lambda = (lambda * 0.3).max(1e-12);
                improved = true;
                jac = jacobian(residuals, &p, &r);
                if converged {
                    return finish(p, &jac, r);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    finish(p, &jac, r)
}

fn finish(params: DVector<f64>, jac: &DMatrix<f64>, residuals: DVector<f64>) -> Option<Solution> {
    params.iter().all(|v| v.is_finite()).then(|| Solution {
        jtj: jac.transpose() * jac,
        params,
        residuals,
    })
}

/// Central differences, step `1e-6·(1 + |p_j|)`.
fn jacobian(
    residuals: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    p: &DVector<f64>,
    r: &DVector<f64>,
) -> DMatrix<f64> {
    let mut jac = DMatrix::zeros(r.len(), p.len());
    for j in 0..p.len() {
        let h = 1e-6 * (1.0 + p[j].abs());
        let mut plus = p.clone();
        plus[j] += h;
        let mut minus = p.clone();
        minus[j] -= h;
        let d = (residuals(&plus) - residuals(&minus)) / (2.0 * h);
        jac.set_column(j, &d);
    }
    jac
}

/// The parameters' standard deviations: `sqrt(diag(σ²·(JᵀJ)⁻¹))` with `σ² = |r|²/(m − n)`;
/// infinite where `JᵀJ` is singular (a parameter the data do not observe).
pub fn sigmas(solution: &Solution) -> DVector<f64> {
    let n = solution.params.len();
    let m = solution.residuals.len();
    let dof = m.saturating_sub(n).max(1) as f64;
    let s2 = solution.residuals.norm_squared() / dof;
    match solution.jtj.clone().try_inverse() {
        Some(inv) => DVector::from_fn(n, |i, _| (s2 * inv[(i, i)]).max(0.0).sqrt()),
        None => DVector::from_element(n, f64::INFINITY),
    }
}
