//! Algebraic (linear least-squares / eigenvector) ellipsoid fits.
//!
//! NXP's 4-, 7- and 10-element fits follow NXP's sensor fusion library `magnetic.c`
//! (`fUpdateMagCalibration4Slow`/`7Slow`/`10Slow`, AN4246 and AN5019), as also found in PJRC
//! `MotionCal`'s `magcal.c` (`fUpdateCalibration4INV`, `7EIG`, `10EIG`):
//! - 4-element: linear least squares `|m|² = 2·m·V + (B² − |V|²)`; fit error
//!   `100·√(E/M)/(2B²)` with `E` the residual sum of squares of that system.
//! - 7/10-element: the eigenvector of the smallest eigenvalue `λ` of `DᵀD` (design matrix with
//!   columns `x², y², z², x, y, z, 1`, or `x², 2xy, 2xz, y², 2yz, z², x, y, z, 1`), unit norm;
//!   ellipsoid matrix `A` (sign chosen so det A > 0), `V = −½·A⁻¹·b`,
//!   `B² = Vᵀ·A·V − c`; fit error `50·√(λ/M)/B²` = `100·√(E/M)/(2B²)` with `E = λ` the
//!   algebraic residual sum of squares. Then `A` is normalised to determinant 1
//!   (`B ← B·det^(−1/6)`) and `soft_iron = √A` (NXP's `invW`).
//!
//! NXP offsets the points by the first reading and scales them by 1/50 µT before building the
//! matrices (for float32 precision); here they are offset by their mean and scaled by their RMS
//! spread (f64). The 4-element result does not depend on that choice; the 7/10-element ones
//! change by far less than the noise.
//!
//! The ellipsoid-specific fit is Li & Griffiths (2004), "Least squares ellipsoid specific
//! fitting", with `k = 4` (constraint `4J − I² = 1`), as in Magneto 1.2+: design columns
//! `x², y², z², 2yz, 2xz, 2xy, 2x, 2y, 2z, 1`, generalised eigenproblem on the reduced scatter
//! matrix `S11 − S12·S22⁻¹·S21`, quadric `xᵀQx + 2Uᵀx + J = 0`, centre `B = −Q⁻¹U`,
//! `hmb = √(BᵀQB − J)`, `Ainv = √Q · Hm/hmb` with `Hcalc = Ainv·(H − B)`. The fit is not
//! translation invariant, so the points are only scaled (which leaves the result unchanged),
//! not offset, to reproduce Magneto's numbers.

use super::{CalibError, FitModel, MagCalibration};
use nalgebra::{Matrix3, SMatrix, SymmetricEigen, Vector3};

/// Accumulated design-matrix products of the fits (upper triangles only).
struct Prepared {
    center: Vector3<f64>,
    scale: f64,
    count: usize,
}

/// Checks finiteness and count, and whether the cloud spans 3-D; returns mean and RMS spread.
fn prepare(
    points: &[Vector3<f64>],
    model: &'static str,
    needed: usize,
) -> Result<Prepared, CalibError> {
    // The finiteness check and the pre-scale (so that 1e300 readings do not overflow the
    // mean) in one pass over the readings.
    let mut largest = 0.0_f64;
    for (index, p) in points.iter().enumerate() {
        if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
            return Err(CalibError::NonFinite { index });
        }
        largest = largest.max(p.amax());
    }
    if points.len() < needed {
        return Err(CalibError::TooFewPoints {
            model,
            needed,
            got: points.len(),
        });
    }
    let pre = largest.max(f64::MIN_POSITIVE);
    let n = points.len() as f64;
    let mut mean = Vector3::zeros();
    for p in points {
        mean += p / pre;
    }
    mean /= n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p / pre - mean;
        cov += d * d.transpose();
    }
    cov /= n;
    let center = mean * pre;
    check_shape(&cov, mean.norm(), pre)?;
    let rms = (cov.trace()).max(0.0).sqrt() * pre;
    if !rms.is_finite() {
        return Err(CalibError::Numerical {
            stage: "point-cloud spread",
        });
    }
    Ok(Prepared {
        center,
        scale: rms,
        count: points.len(),
    })
}

/// Classifies a cloud from its covariance (in units scaled by `pre`) and mean length.
fn check_shape(cov: &Matrix3<f64>, mean_norm: f64, pre: f64) -> Result<(), CalibError> {
    let eig = SymmetricEigen::try_new(*cov, 1e-15, 200).ok_or(CalibError::Numerical {
        stage: "point-cloud covariance",
    })?;
    let mut sd: Vec<f64> = eig.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
    sd.sort_by(|a, b| b.total_cmp(a));
    let (largest, mid, smallest) = (sd[0], sd[1], sd[2]);
    if largest <= 1e-3 * mean_norm || largest * pre <= f64::MIN_POSITIVE * 1e6 {
        return Err(CalibError::Degenerate {
            shape: "one cluster",
            ratio_mid: if largest > 0.0 { mid / largest } else { 0.0 },
            ratio_min: if largest > 0.0 {
                smallest / largest
            } else {
                0.0
            },
            hint: "the readings barely change: rotate the sensor through many orientations",
        });
    }
    let ratio_mid = mid / largest;
    let ratio_min = smallest / largest;
    if ratio_mid < 0.02 {
        return Err(CalibError::Degenerate {
            shape: "a line",
            ratio_mid,
            ratio_min,
            hint: "the readings lie on a line: rotate the sensor about more than one axis",
        });
    }
    if ratio_min < 0.02 {
        return Err(CalibError::Degenerate {
            shape: "a plane",
            ratio_mid,
            ratio_min,
            hint: "the readings lie in a plane (turned about one axis only): tilt the sensor too",
        });
    }
    Ok(())
}

/// Principal square root of a symmetric positive-definite matrix.
pub(crate) fn sqrtm_spd(a: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let eig = SymmetricEigen::try_new(*a, 1e-15, 200)?;
    if eig.eigenvalues.iter().any(|&l| !(l > 0.0 && l.is_finite())) {
        return None;
    }
    let d = Matrix3::from_diagonal(&eig.eigenvalues.map(f64::sqrt));
    let r = eig.eigenvectors * d * eig.eigenvectors.transpose();
    Some((r + r.transpose()) * 0.5)
}

/// Smallest eigenpair of a symmetric matrix given by its upper triangle.
fn smallest_eigenvector<const N: usize>(
    m: SMatrix<f64, N, N>,
) -> Result<(f64, nalgebra::DVector<f64>), CalibError> {
    let mut m = nalgebra::DMatrix::from_fn(N, N, |i, j| m[(i, j)]);
    for i in 0..N {
        for j in 0..i {
            m[(i, j)] = m[(j, i)];
        }
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(CalibError::Numerical {
            stage: "design matrix (overflow)",
        });
    }
    let eig = SymmetricEigen::try_new(m, 1e-15, 500).ok_or(CalibError::Numerical {
        stage: "eigen-decomposition",
    })?;
    let mut j = 0;
    for i in 1..N {
        if eig.eigenvalues[i] < eig.eigenvalues[j] {
            j = i;
        }
    }
    Ok((eig.eigenvalues[j], eig.eigenvectors.column(j).into_owned()))
}

/// Builds the calibration from an ellipsoid `(x−V)ᵀA(x−V) = B²` in scaled coordinates.
fn finish(
    model: FitModel,
    prep: &Prepared,
    a: &Matrix3<f64>,
    v_scaled: &Vector3<f64>,
    b2_unnormalised: f64,
    fit_error_percent: f64,
) -> Result<MagCalibration, CalibError> {
    let name = model.as_str();
    let det = a.determinant();
    if !(det > 0.0 && det.is_finite() && b2_unnormalised > 0.0 && b2_unnormalised.is_finite()) {
        return Err(CalibError::NotEllipsoid {
            model: name,
            detail: "the fitted quadric has no positive radius",
        });
    }
    let a_n = a / det.cbrt();
    let soft_iron = sqrtm_spd(&a_n).ok_or(CalibError::NotEllipsoid {
        model: name,
        detail: "the fitted quadric is not positive definite (a hyperboloid)",
    })?;
    let b = b2_unnormalised.sqrt() * det.powf(-1.0 / 6.0) * prep.scale;
    let hard_iron = prep.center + v_scaled * prep.scale;
    if !(b.is_finite() && hard_iron.iter().all(|v| v.is_finite()) && b > 0.0) {
        return Err(CalibError::Numerical {
            stage: "calibration from the ellipsoid",
        });
    }
    Ok(MagCalibration {
        model,
        hard_iron,
        soft_iron,
        field_strength: b,
        raw_field_strength: b,
        fit_error_percent,
        samples_used: prep.count,
    })
}

/// NXP 4-element fit: hard iron and field strength, `soft_iron` = identity
/// (`m_cal = soft_iron · (m_raw − hard_iron)` with `|m_cal| = B`).
///
/// Needs at least 4 points spanning 3-D. Units of the result are those of the points.
pub fn fit_four(points: &[Vector3<f64>]) -> Result<MagCalibration, CalibError> {
    let prep = prepare(points, "4-element", 4)?;
    let mut xtx = SMatrix::<f64, 4, 4>::zeros();
    let mut xty = nalgebra::Vector4::<f64>::zeros();
    let mut yty = 0.0;
    for p in points {
        let d = (p - prep.center) / prep.scale;
        let row = nalgebra::Vector4::new(d.x, d.y, d.z, 1.0);
        let y = d.norm_squared();
        xtx += row * row.transpose();
        xty += row * y;
        yty += y * y;
    }
    let chol = nalgebra::Cholesky::new(xtx).ok_or(CalibError::Numerical {
        stage: "4-element normal equations",
    })?;
    let beta = chol.solve(&xty);
    // E = YᵀY − 2βᵀXᵀY + βᵀXᵀXβ
    let e = (yty - 2.0 * beta.dot(&xty) + beta.dot(&(xtx * beta))).max(0.0);
    let v = Vector3::new(beta[0], beta[1], beta[2]) * 0.5;
    let b2 = beta[3] + v.norm_squared();
    if !(b2 > 0.0 && b2.is_finite()) {
        return Err(CalibError::NotEllipsoid {
            model: "4-element",
            detail: "the fitted sphere has no positive radius",
        });
    }
    let fit_error = (e / prep.count as f64).sqrt() * 100.0 / (2.0 * b2);
    finish(
        FitModel::Four,
        &prep,
        &Matrix3::identity(),
        &v,
        b2,
        fit_error,
    )
}

/// NXP 7-element fit: hard iron and a diagonal soft iron of determinant 1, and `B`
/// (`m_cal = soft_iron · (m_raw − hard_iron)` with `|m_cal| = B`).
///
/// Needs at least 7 points spanning 3-D.
pub fn fit_seven(points: &[Vector3<f64>]) -> Result<MagCalibration, CalibError> {
    let prep = prepare(points, "7-element", 7)?;
    let mut m = SMatrix::<f64, 7, 7>::zeros();
    for p in points {
        let d = (p - prep.center) / prep.scale;
        let row = [d.x * d.x, d.y * d.y, d.z * d.z, d.x, d.y, d.z, 1.0];
        for i in 0..7 {
            for j in i..7 {
                m[(i, j)] += row[i] * row[j];
            }
        }
    }
    let (lambda, mut v) = smallest_eigenvector(m)?;
    if v[0] * v[1] * v[2] < 0.0 {
        v = -v;
    }
    if !(v[0] > 0.0 && v[1] > 0.0 && v[2] > 0.0) {
        return Err(CalibError::NotEllipsoid {
            model: "7-element",
            detail: "the diagonal terms have mixed signs",
        });
    }
    let a = Matrix3::from_diagonal(&Vector3::new(v[0], v[1], v[2]));
    let center = Vector3::new(-0.5 * v[3] / v[0], -0.5 * v[4] / v[1], -0.5 * v[5] / v[2]);
    let b2 = -v[6]
        + (0..3)
            .map(|l| a[(l, l)] * center[l] * center[l])
            .sum::<f64>();
    let fit_error = 50.0 * (lambda.abs() / prep.count as f64).sqrt() / b2.abs();
    finish(FitModel::Seven, &prep, &a, &center, b2, fit_error)
}

/// Exponents `(a, b, c)` of the monomials `x^a·y^b·z^c` of degree ≤ 4 (35 of them), in the
/// order the fast accumulation sums them.
const MONOMIALS: [(u8, u8, u8); 35] = {
    let mut out = [(0, 0, 0); 35];
    let mut k = 0;
    let mut deg = 0;
    while deg <= 4 {
        let mut a = deg;
        loop {
            let mut b = deg - a;
            loop {
                let c = deg - a - b;
                out[k] = (a, b, c);
                k += 1;
                if b == 0 {
                    break;
                }
                b -= 1;
            }
            if a == 0 {
                break;
            }
            a -= 1;
        }
        deg += 1;
    }
    out
};

fn monomial_index(a: u8, b: u8, c: u8) -> usize {
    MONOMIALS.iter().position(|&m| m == (a, b, c)).unwrap_or(0)
}

/// Sums of the 35 monomials of degree ≤ 4 of `p − center` over all points: everything the
/// 10-element design product `DᵀD` needs (its 55 distinct entries are sums of these), in one
/// pass with 35 accumulators instead of 55.
fn moments4(points: &[Vector3<f64>], center: &Vector3<f64>) -> [f64; 35] {
    let mut acc = [0.0_f64; 35];
    for p in points {
        let x = p.x - center.x;
        let y = p.y - center.y;
        let z = p.z - center.z;
        let (xx, yy, zz, xy, xz, yz) = (x * x, y * y, z * z, x * y, x * z, y * z);
        let m = [
            1.0,
            x,
            y,
            z,
            xx,
            xy,
            xz,
            yy,
            yz,
            zz,
            xx * x,
            xx * y,
            xx * z,
            xy * y,
            xy * z,
            xz * z,
            yy * y,
            yy * z,
            yz * z,
            zz * z,
            xx * xx,
            xx * xy,
            xx * xz,
            xx * yy,
            xx * yz,
            xx * zz,
            xy * yy,
            xy * yz,
            xy * zz,
            xz * zz,
            yy * yy,
            yy * yz,
            yy * zz,
            yz * zz,
            zz * zz,
        ];
        for (a, v) in acc.iter_mut().zip(m) {
            *a += v;
        }
    }
    acc
}

/// The 10-element fit's columns `x², 2xy, 2xz, y², 2yz, z², x, y, z, 1` as (factor, exponents).
const TEN_COLUMNS: [(f64, (u8, u8, u8)); 10] = [
    (1.0, (2, 0, 0)),
    (2.0, (1, 1, 0)),
    (2.0, (1, 0, 1)),
    (1.0, (0, 2, 0)),
    (2.0, (0, 1, 1)),
    (1.0, (0, 0, 2)),
    (1.0, (1, 0, 0)),
    (1.0, (0, 1, 0)),
    (1.0, (0, 0, 1)),
    (1.0, (0, 0, 0)),
];

/// Fast preparation for [`fit_ten`]: mean in one pass, moments about it in a second, the
/// degeneracy checks from the second moments. `None` if the fast path overflows or meets a
/// non-finite value (then the careful path runs and reports it).
fn prepare_ten_fast(
    points: &[Vector3<f64>],
) -> Option<Result<(Prepared, SMatrix<f64, 10, 10>), CalibError>> {
    if points.len() < 10 {
        return None;
    }
    let n = points.len() as f64;
    let sum: Vector3<f64> = points.iter().sum();
    let mean = sum / n;
    if !mean.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mo = moments4(points, &mean);
    if mo.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let m2 = |a, b, c| mo[monomial_index(a, b, c)] / n;
    // Covariance (first moments about the mean are ~0 but subtract them for accuracy).
    let m1 = Vector3::new(m2(1, 0, 0), m2(0, 1, 0), m2(0, 0, 1));
    let cov = Matrix3::new(
        m2(2, 0, 0),
        m2(1, 1, 0),
        m2(1, 0, 1),
        m2(1, 1, 0),
        m2(0, 2, 0),
        m2(0, 1, 1),
        m2(1, 0, 1),
        m2(0, 1, 1),
        m2(0, 0, 2),
    ) - m1 * m1.transpose();
    if let Err(e) = check_shape(&cov, mean.norm(), 1.0) {
        return Some(Err(e));
    }
    let scale = cov.trace().max(0.0).sqrt();
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let inv = 1.0 / scale;
    let mut m = SMatrix::<f64, 10, 10>::zeros();
    for (i, (fi, ei)) in TEN_COLUMNS.iter().enumerate() {
        for (j, (fj, ej)) in TEN_COLUMNS.iter().enumerate().skip(i) {
            let (a, b, c) = (ei.0 + ej.0, ei.1 + ej.1, ei.2 + ej.2);
            let deg = i32::from(a + b + c);
            m[(i, j)] = fi * fj * mo[monomial_index(a, b, c)] * inv.powi(deg);
        }
    }
    Some(Ok((
        Prepared {
            center: mean,
            scale,
            count: points.len(),
        },
        m,
    )))
}

/// NXP 10-element fit: hard iron and a full symmetric soft iron of determinant 1, and `B`
/// (`m_cal = soft_iron · (m_raw − hard_iron)` with `|m_cal| = B`).
///
/// Needs at least 10 points spanning 3-D; fails with [`CalibError::NotEllipsoid`] if the best
/// quadric is not an ellipsoid (use [`fit_ellipsoid`], which always returns one).
pub fn fit_ten(points: &[Vector3<f64>]) -> Result<MagCalibration, CalibError> {
    let (prep, m) = if let Some(r) = prepare_ten_fast(points) {
        r?
    } else {
        let prep = prepare(points, "10-element", 10)?;
        let mut m = SMatrix::<f64, 10, 10>::zeros();
        for p in points {
            let d = (p - prep.center) / prep.scale;
            let row = TEN_COLUMNS.map(|(f, (a, b, c))| {
                f * d.x.powi(i32::from(a)) * d.y.powi(i32::from(b)) * d.z.powi(i32::from(c))
            });
            for i in 0..10 {
                for j in i..10 {
                    m[(i, j)] += row[i] * row[j];
                }
            }
        }
        (prep, m)
    };
    let (lambda, mut v) = smallest_eigenvector(m)?;
    let mut a = Matrix3::new(v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5]);
    if a.determinant() < 0.0 {
        a = -a;
        v = -v;
    }
    if a.trace() < 0.0 {
        return Err(CalibError::NotEllipsoid {
            model: "10-element",
            detail: "the quadric is a hyperboloid",
        });
    }
    let inv_a = a.try_inverse().ok_or(CalibError::NotEllipsoid {
        model: "10-element",
        detail: "the ellipsoid matrix is singular",
    })?;
    let center = inv_a * Vector3::new(v[6], v[7], v[8]) * -0.5;
    let b2 = (center.dot(&(a * center)) - v[9]).abs();
    let fit_error = 50.0 * (lambda.abs() / prep.count as f64).sqrt() / b2;
    finish(FitModel::Ten, &prep, &a, &center, b2, fit_error)
}

/// Li & Griffiths (2004) ellipsoid-specific fit as Magneto computes it; the result always is an
/// ellipsoid (`m_cal = soft_iron · (m_raw − hard_iron)`, `soft_iron` of determinant 1 and
/// `|m_cal| = B`; call [`MagCalibration::with_field_strength`] with Magneto's `Hm` to get its
/// `Ainv` as `soft_iron` and its `B` as `hard_iron`).
///
/// The fit error is NXP's, computed from the algebraic residuals of the fitted quadric
/// normalised as in [`fit_ten`] (unit coefficient vector), so that it compares across fits.
pub fn fit_ellipsoid(points: &[Vector3<f64>]) -> Result<MagCalibration, CalibError> {
    let prep0 = prepare(points, "ellipsoid", 10)?;
    // Scale only (about the origin): the fit is scale-invariant but not translation-invariant.
    let scale =
        points.iter().map(Vector3::norm_squared).sum::<f64>().sqrt() / (points.len() as f64).sqrt();
    let scale = if scale.is_finite() && scale > 0.0 {
        scale
    } else {
        prep0.scale
    };
    let prep = Prepared {
        center: Vector3::zeros(),
        scale,
        count: prep0.count,
    };
    let mut s = SMatrix::<f64, 10, 10>::zeros();
    for p in points {
        let d = p / scale;
        let (x, y, z) = (d.x, d.y, d.z);
        let row = [
            x * x,
            y * y,
            z * z,
            2.0 * y * z,
            2.0 * x * z,
            2.0 * x * y,
            2.0 * x,
            2.0 * y,
            2.0 * z,
            1.0,
        ];
        for i in 0..10 {
            for j in i..10 {
                s[(i, j)] += row[i] * row[j];
            }
        }
    }
    for i in 0..10 {
        for j in 0..i {
            s[(i, j)] = s[(j, i)];
        }
    }
    if s.iter().any(|v| !v.is_finite()) {
        return Err(CalibError::Numerical {
            stage: "ellipsoid scatter matrix (overflow)",
        });
    }
    let s11: SMatrix<f64, 6, 6> = s.fixed_view::<6, 6>(0, 0).into_owned();
    let s12: SMatrix<f64, 6, 4> = s.fixed_view::<6, 4>(0, 6).into_owned();
    let s22: SMatrix<f64, 4, 4> = s.fixed_view::<4, 4>(6, 6).into_owned();
    let s22_inv = nalgebra::Cholesky::new(s22)
        .ok_or(CalibError::Numerical {
            stage: "ellipsoid fit (S22 singular)",
        })?
        .inverse();
    let mut reduced = s11 - s12 * s22_inv * s12.transpose();
    reduced = (reduced + reduced.transpose()) * 0.5;
    // Tiny ridge so that noise-free data (a singular reduced matrix) still factorises. Scaled
    // by S11 rather than by the reduced matrix: the reduction cancels, and its rounding grows
    // with S11 (as (|centre|/radius)⁴ for a cloud away from the origin, which is not
    // subtracted here); scaled by the reduced trace, a noise-free cloud 5 radii off the origin
    // failed to factorise (core/tests/prop_calibration.rs).
    let ridge = 1e-13 * s11.trace().abs().max(f64::MIN_POSITIVE);
    for i in 0..6 {
        reduced[(i, i)] += ridge;
    }
    let chol = nalgebra::Cholesky::new(reduced).ok_or(CalibError::Numerical {
        stage: "ellipsoid fit (reduced scatter matrix not positive definite)",
    })?;
    let l = chol.l();
    let l_inv = l.try_inverse().ok_or(CalibError::Numerical {
        stage: "ellipsoid fit (triangular inverse)",
    })?;
    // Constraint matrix C (k = 4): 4J − I² = v1ᵀ C v1.
    let mut c = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c[(i, j)] = if i == j { -1.0 } else { 1.0 };
        }
        c[(i + 3, i + 3)] = -4.0;
    }
    // S v = λ C v  ⇔  (L⁻¹ C L⁻ᵀ) w = (1/λ) w with w = Lᵀ v; the one positive eigenvalue wins.
    let mut sym = l_inv * c * l_inv.transpose();
    sym = (sym + sym.transpose()) * 0.5;
    let eig = SymmetricEigen::try_new(sym, 1e-15, 500).ok_or(CalibError::Numerical {
        stage: "ellipsoid fit eigen-decomposition",
    })?;
    let mut j = 0;
    for i in 1..6 {
        if eig.eigenvalues[i] > eig.eigenvalues[j] {
            j = i;
        }
    }
    if eig.eigenvalues[j].is_nan() || eig.eigenvalues[j] <= 0.0 {
        return Err(CalibError::NotEllipsoid {
            model: "ellipsoid",
            detail: "no positive generalised eigenvalue",
        });
    }
    let w = eig.eigenvectors.column(j).into_owned();
    let v1 = l_inv.transpose() * w;
    let v2 = -(s22_inv * s12.transpose() * v1);
    let (a, b, cc, f, g, h) = (v1[0], v1[1], v1[2], v1[3], v1[4], v1[5]);
    let mut q = Matrix3::new(a, h, g, h, b, f, g, f, cc);
    let mut u = Vector3::new(v2[0], v2[1], v2[2]);
    let mut jj = v2[3];
    if q.trace() < 0.0 {
        q = -q;
        u = -u;
        jj = -jj;
    }
    let q_inv = q.try_inverse().ok_or(CalibError::NotEllipsoid {
        model: "ellipsoid",
        detail: "the ellipsoid matrix is singular",
    })?;
    let center = -(q_inv * u);
    let hmb2 = center.dot(&(q * center)) - jj;
    // NXP-style fit error from the quadric with unit coefficient vector (columns as in fit_ten).
    let coeff_norm =
        (a * a + b * b + cc * cc + f * f + g * g + h * h + 4.0 * u.norm_squared() + jj * jj).sqrt();
    let mut e = 0.0;
    for p in points {
        let d = p / scale;
        let r = d.dot(&(q * d)) + 2.0 * u.dot(&d) + jj;
        e += r * r;
    }
    let lambda = e / (coeff_norm * coeff_norm);
    let fit_error = 50.0 * (lambda / prep.count as f64).sqrt() / (hmb2.abs() / coeff_norm);
    finish(FitModel::Ellipsoid, &prep, &q, &center, hmb2, fit_error)
}

/// Magneto's outlier rejection: drops readings whose raw length `|m_raw|` differs from the mean
/// raw length by more than `sigma_factor` standard deviations (Magneto asks "reject if >
/// d·sigma from mean"). Returns the kept readings and the indices of the rejected ones.
/// Non-finite readings are always rejected; `sigma_factor ≤ 0` or NaN keeps every finite one.
pub fn reject_raw_norm_outliers(
    points: &[Vector3<f64>],
    sigma_factor: f64,
) -> (Vec<Vector3<f64>>, Vec<usize>) {
    let finite: Vec<bool> = points
        .iter()
        .map(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    let norms: Vec<f64> = points.iter().map(Vector3::norm).collect();
    let good: Vec<f64> = norms
        .iter()
        .zip(&finite)
        .filter(|(n, f)| **f && n.is_finite())
        .map(|(n, _)| *n)
        .collect();
    let count = good.len().max(1) as f64;
    let mean = good.iter().sum::<f64>() / count;
    let sigma = (good.iter().map(|n| (n - mean).powi(2)).sum::<f64>() / count).sqrt();
    let mut kept = Vec::with_capacity(points.len());
    let mut rejected = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let ok = finite[i]
            && norms[i].is_finite()
            && (sigma_factor.is_nan()
                || sigma_factor <= 0.0
                || (norms[i] - mean).abs() <= sigma_factor * sigma);
        if ok {
            kept.push(*p);
        } else {
            rejected.push(i);
        }
    }
    (kept, rejected)
}
