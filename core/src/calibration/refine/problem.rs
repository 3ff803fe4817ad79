//! The least-squares problem of the refinement: the parameters (hard iron and the free entries
//! of `W = soft_iron / B`, plus `sin(inclination)` in the joint fit), the radial and inclination
//! residuals divided by their noise gains (the Sampson distance), their exact Jacobian rows and
//! the weighted normal equations. The model is stated in the parent module's docs.

use crate::calibration::{FitModel, MagCalibration};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// The soft iron's free entries: one (a sphere, the 4-element model), three (a diagonal, 7) or
/// six (a full symmetric matrix: 10, ellipsoid, joint).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Shape {
    Sphere,
    Diagonal,
    Full,
}

impl Shape {
    pub(super) fn of(model: FitModel) -> Self {
        match model {
            FitModel::Four => Self::Sphere,
            FitModel::Seven => Self::Diagonal,
            _ => Self::Full,
        }
    }
    pub(super) fn count(self) -> usize {
        match self {
            Self::Sphere => 1,
            Self::Diagonal => 3,
            Self::Full => 6,
        }
    }
}

/// `W` from the parameter vector.
pub(super) fn w_from(shape: Shape, p: &[f64]) -> Matrix3<f64> {
    match shape {
        Shape::Sphere => Matrix3::identity() * p[3],
        Shape::Diagonal => Matrix3::from_diagonal(&Vector3::new(p[3], p[4], p[5])),
        Shape::Full => Matrix3::new(p[3], p[4], p[5], p[4], p[6], p[7], p[5], p[7], p[8]),
    }
}

/// The parameter vector of a calibration (without the joint fit's inclination).
pub(super) fn params_from(shape: Shape, cal: &MagCalibration) -> Vec<f64> {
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
pub(super) struct Problem<'a> {
    pub(super) shape: Shape,
    pub(super) mag: &'a [Vector3<f64>],
    pub(super) down: Option<&'a [Vector3<f64>]>,
    /// Divide each radial residual by its first-order noise gain `g = |W·û|` (the Sampson
    /// distance: the radial residual's standard deviation for isotropic raw noise is `σ·g`), so
    /// that the fit does not shrink `W` along the covered directions to reduce the calibrated
    /// noise, a bias of order σ² that partial coverage amplifies.
    pub(super) sampson: bool,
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
    pub(super) fn param_count(&self) -> usize {
        3 + self.shape.count() + usize::from(self.down.is_some())
    }

    /// Residuals (radial first, then inclination).
    pub(super) fn residuals(&self, p: &[f64]) -> Vec<f64> {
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
    pub(super) fn cost(&self, p: &[f64], weights: &[f64]) -> f64 {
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
    pub(super) fn normal(&self, p: &[f64], weights: &[f64]) -> (DMatrix<f64>, DVector<f64>, f64) {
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

#[cfg(test)]
mod tests {
    use super::{Shape, inclination_gain, radial_gain};
    use nalgebra::{Matrix3, Vector3};

    /// `W` from the parameter layout of `Uncertainty::covariance` (`w`; `w_xx, w_yy, w_zz`;
    /// `w_xx, w_xy, w_xz, w_yy, w_yz, w_zz`), written out independently of `w_from`.
    fn w_of(shape: Shape, p: &[f64]) -> Matrix3<f64> {
        match shape {
            Shape::Sphere => Matrix3::from_diagonal_element(p[3]),
            Shape::Diagonal => Matrix3::from_diagonal(&Vector3::new(p[3], p[4], p[5])),
            Shape::Full => Matrix3::new(p[3], p[4], p[5], p[4], p[6], p[7], p[5], p[7], p[8]),
        }
    }

    /// The two noise gains by their definitions in the module docs: `|W·û|` and
    /// `|W·(I − ûûᵀ)·d̂| / |u|`, with `u = W·(m − h)`.
    fn gains_by_definition(
        shape: Shape,
        p: &[f64],
        m: &Vector3<f64>,
        down: &Vector3<f64>,
    ) -> [f64; 2] {
        let w = w_of(shape, p);
        let u = w * (m - Vector3::new(p[0], p[1], p[2]));
        let uh = u.normalize();
        let projector = Matrix3::identity() - uh * uh.transpose();
        [(w * uh).norm(), (w * projector * down).norm() / u.norm()]
    }

    #[test]
    fn noise_gains_and_their_gradients_match_the_definitions() {
        // One reading about 50 raw units from the hard iron, W of order 1/50 (|u| ≈ 1), and a
        // down vector 50° from the field (far from the inclination gain's floor).
        let m = Vector3::new(38.0, -41.0, 52.0);
        let down = Vector3::new(0.3, -0.2, -0.93).normalize();
        let cases = [
            (Shape::Sphere, vec![5.0, -3.0, 2.0, 0.0205]),
            (Shape::Diagonal, vec![5.0, -3.0, 2.0, 0.021, 0.019, 0.0202]),
            (
                Shape::Full,
                vec![
                    5.0, -3.0, 2.0, 0.021, 0.0011, -0.0015, 0.019, 0.0008, 0.0202,
                ],
            ),
        ];
        for (shape, p) in cases {
            let np = p.len();
            let w = w_of(shape, &p);
            let d = m - Vector3::new(p[0], p[1], p[2]);
            let u = w * d;
            let (n, uh) = (u.norm(), u.normalize());
            let (mut grad_radial, mut grad_incl, mut tmp) =
                (vec![0.0; np], vec![0.0; np], vec![0.0; np]);
            let g_radial = radial_gain(shape, &w, &d, &uh, n, &mut grad_radial, &mut tmp);
            let g_incl = inclination_gain(
                shape,
                &w,
                &d,
                &uh,
                n,
                &down,
                g_radial,
                Some((&mut grad_incl, &mut tmp)),
            );
            let grad = [grad_radial, grad_incl];
            let want = gains_by_definition(shape, &p, &m, &down);
            for (k, got) in [g_radial, g_incl].into_iter().enumerate() {
                assert!(
                    (got - want[k]).abs() < 1e-12 * want[k],
                    "{k}: {got} vs {}",
                    want[k]
                );
            }
            // Central differences of the definitions: steps of 1e-4 raw units for the hard
            // iron and 1e-8 for the W entries (relative steps ~1e-6; truncation error ~1e-12).
            for k in 0..np {
                let step = if k < 3 { 1e-4 } else { 1e-8 };
                let (mut plus, mut minus) = (p.clone(), p.clone());
                plus[k] += step;
                minus[k] -= step;
                let (gp, gm) = (
                    gains_by_definition(shape, &plus, &m, &down),
                    gains_by_definition(shape, &minus, &m, &down),
                );
                for g in 0..2 {
                    let numeric = (gp[g] - gm[g]) / (2.0 * step);
                    let scale = if k < 3 {
                        want[g] / 50.0
                    } else {
                        want[g] / 0.02
                    };
                    assert!(
                        (grad[g][k] - numeric).abs() < 1e-6 * scale,
                        "gain {g}, parameter {k}: {} vs {numeric}",
                        grad[g][k]
                    );
                }
            }
        }
    }
}
