//! Property tests (proptest) of the calibration fits' invariance: rotating the raw cloud by `R`
//! and translating it by `t` (`m' = R·m + t`) must move the fit accordingly. In the model
//! `m_cal = soft_iron · (m_raw − hard_iron)`, `m = h + S⁻¹·B·u` with `|u| = 1` becomes
//! `m' = (R·h + t) + (R·S·Rᵀ)⁻¹·B·(R·u)`, so the fit of the moved cloud is
//! `hard_iron' = R·h + t`, `soft_iron' = R·S·Rᵀ` (the matrix conjugated by the rotation), and the
//! field strength `B` is unchanged.
//!
//! Two kinds of statement:
//! - **Noise-free clouds** (points exactly on the ellipsoid): every fit recovers the truth, so
//!   the fit of the moved cloud is the moved truth. 4-element on spheres, 7-element on
//!   axis-aligned ellipsoids (moved by the 24 rotations that keep the axes: signed
//!   permutations), 10-element and Li–Griffiths on any ellipsoid, any rotation.
//! - **Noisy clouds** (1 % of B): the fit of the moved cloud equals the moved fit of the
//!   original cloud, for the fits whose problem is itself invariant: the 4-element linear least
//!   squares of `|m|²` (rotation- and translation-invariant), the 7-element eigenvector under
//!   signed permutations (they permute the coefficient vector, keeping its unit norm), the
//!   Li–Griffiths fit (its constraint `4J − I² = 1` is made of rotation invariants of the
//!   quadric's matrix, which translation does not change). The 10-element fit's unit-norm
//!   constraint counts each off-diagonal coefficient once instead of twice (not the Frobenius
//!   norm), so under rotation it is only equivariant up to second order in the noise: checked with a
//!   tolerance of second order in the noise.
//!
//! # Tolerances
//! Relative to `B` (centre and field) and absolute for the dimensionless soft iron:
//! - The centred fits (4, 7, 10-element: points offset by their mean, scaled by their spread)
//!   build their scatter matrix from sums over `N = 200` points, each entry rounded by at most
//!   `N·EPS ≈ 4.4e-14` relative; the eigenvector (or the 4×4 solve) passes that on times a
//!   condition factor of order 10 for these clouds (axis ratios ≤ 1.6/0.6): **`1e-12`**.
//!   Measured over the 48 cases: ≤ 1.1e-14.
//! - The Li–Griffiths fit does not centre the points (to reproduce Magneto it only scales them),
//!   so its degree-4 monomials of points at `(1 + k)·B` from the origin (`k = |centre|/B`) carry
//!   rounding `(1 + k)⁴` times larger, cancelled again in the reduction `S11 − S12·S22⁻¹·S21`;
//!   the ridge that keeps a noise-free (singular) reduced matrix factorisable is of the same
//!   order (`1e-13·tr S11`). Hence **`1e-10·(1 + k)⁴`**: the one-rounding estimate
//!   (`~4e-13·(1 + k)⁴`) times 250 for the generalised eigenproblem's gap, which these clouds
//!   do not bound tightly. Measured: ≤ 1.1e-11·(1 + k)⁴ (1.3e-8 at k = 4.9).
//! - The 10-element fit under rotation with noise: its minimiser moves by the change of
//!   constraint times `λ_min/gap`, and `λ_min` is of the order of the noise variance: second
//!   order, **`10·σ²`** with `σ = 0.01` (relative noise). Measured: ≤ 2.0e-4 ≈ 2σ².

use imulab_core::calibration::{MagCalibration, fit_ellipsoid, fit_four, fit_seven, fit_ten};
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const POINTS: usize = 200;
/// The centred fits.
const TOL: f64 = 1e-12;
/// Relative noise of the noisy clouds.
const SIGMA: f64 = 0.01;

/// Tolerance for a fit; `offset` is the larger `|centre|/B` of the clouds compared.
fn tol_for(fit: &MagCalibration, offset: f64) -> f64 {
    if fit.model == imulab_core::calibration::FitModel::Ellipsoid {
        1e-10 * (1.0 + offset).powi(4)
    } else {
        TOL
    }
}

fn config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0xCA1_5EED),
        ..Config::default()
    }
}

/// Fibonacci-sphere directions: evenly covering the sphere (a full calibration tumble).
fn directions() -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..POINTS)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / POINTS as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// Gaussian-ish noise (sum of four uniforms, unit variance) from a xorshift seeded by the case.
fn noise(seed: u64, sigma: f64) -> Vec<Vector3<f64>> {
    let mut state = seed | 1;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    // Four uniforms on [−½, ½) have variance 4/12 = 1/3: scale by √3.
    let mut normal = move || (uniform() + uniform() + uniform() + uniform()) * 3f64.sqrt();
    (0..POINTS)
        .map(|_| Vector3::new(normal(), normal(), normal()) * sigma)
        .collect()
}

#[derive(Clone, Debug)]
struct Truth {
    hard_iron: Vector3<f64>,
    /// Symmetric positive definite, determinant 1.
    soft_iron: Matrix3<f64>,
    field: f64,
}

impl Truth {
    /// `m_raw = h + S⁻¹·B·u` for each direction `u` (plus noise).
    fn cloud(&self, noise: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let inv = self
            .soft_iron
            .try_inverse()
            .unwrap_or_else(Matrix3::identity);
        directions()
            .iter()
            .zip(noise)
            .map(|(u, n)| self.hard_iron + inv * (u * self.field) + n)
            .collect()
    }
}

fn rotation() -> impl Strategy<Value = Rotation3<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("norm ≥ 0.1", |c| {
            c.iter().map(|x| x * x).sum::<f64>() >= 0.01
        })
        .prop_map(|c| {
            UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3]))
                .to_rotation_matrix()
        })
}

/// The 24 rotations that map the coordinate axes onto themselves (signed permutation matrices
/// of determinant +1).
fn axis_rotation() -> impl Strategy<Value = Rotation3<f64>> {
    (0..6usize, 0..4usize).prop_map(|(p, s)| {
        let perms = [
            [0, 1, 2],
            [1, 2, 0],
            [2, 0, 1],
            [0, 2, 1],
            [2, 1, 0],
            [1, 0, 2],
        ];
        let perm = perms[p];
        // Odd permutations need an odd number of sign flips for det +1.
        let odd = p >= 3;
        let signs = match (s, odd) {
            (0, false) => [1.0, 1.0, 1.0],
            (1, false) => [1.0, -1.0, -1.0],
            (2, false) => [-1.0, 1.0, -1.0],
            (3, false) => [-1.0, -1.0, 1.0],
            (0, true) => [-1.0, -1.0, -1.0],
            (1, true) => [-1.0, 1.0, 1.0],
            (2, true) => [1.0, -1.0, 1.0],
            _ => [1.0, 1.0, -1.0],
        };
        let m = Matrix3::from_fn(|r, c| if perm[r] == c { signs[r] } else { 0.0 });
        Rotation3::from_matrix_unchecked(m)
    })
}

fn vector(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// A soft iron with eigenvalues in [0.6, 1.6] along random axes (or the coordinate axes),
/// normalised to determinant 1.
fn soft_iron(axis_aligned: bool) -> impl Strategy<Value = Matrix3<f64>> {
    (rotation(), prop::array::uniform3(0.6f64..1.6)).prop_map(move |(r, e)| {
        let d = Matrix3::from_diagonal(&Vector3::from(e));
        let m = if axis_aligned {
            d
        } else {
            r.matrix() * d * r.matrix().transpose()
        };
        let m = (m + m.transpose()) * 0.5;
        m / m.determinant().cbrt()
    })
}

fn truth(axis_aligned: bool, sphere: bool) -> impl Strategy<Value = Truth> {
    (vector(60.0), soft_iron(axis_aligned), 20.0f64..70.0).prop_map(
        move |(hard_iron, soft_iron, field)| Truth {
            hard_iron,
            soft_iron: if sphere {
                Matrix3::identity()
            } else {
                soft_iron
            },
            field,
        },
    )
}

type Fit = fn(&[Vector3<f64>]) -> Result<MagCalibration, imulab_core::calibration::CalibError>;

/// The largest of the centre, matrix and field differences between `fit` and the expected
/// values, relative to `B`.
fn distance(
    fit: &MagCalibration,
    hard_iron: &Vector3<f64>,
    soft_iron: &Matrix3<f64>,
    field: f64,
) -> f64 {
    let b = field.abs().max(1e-300);
    ((fit.hard_iron - hard_iron).amax() / b)
        .max((fit.soft_iron - soft_iron).amax())
        .max((fit.raw_field_strength - field).abs() / b)
}

fn moved(points: &[Vector3<f64>], r: &Rotation3<f64>, t: &Vector3<f64>) -> Vec<Vector3<f64>> {
    points.iter().map(|p| r * p + t).collect()
}

fn run(fit: Fit, points: &[Vector3<f64>]) -> Result<MagCalibration, TestCaseError> {
    fit(points).map_err(|e| TestCaseError::fail(format!("fit failed: {e}")))
}

/// The noise-free statement: the fit of the moved cloud is the moved truth.
fn check_truth(
    fit: Fit,
    truth: &Truth,
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Result<(), TestCaseError> {
    let zero = vec![Vector3::zeros(); POINTS];
    let cloud = moved(&truth.cloud(&zero), r, t);
    let got = run(fit, &cloud)?;
    let rm = r.matrix();
    let expected_soft = rm * truth.soft_iron * rm.transpose();
    let centre = r * truth.hard_iron + t;
    let d = distance(&got, &centre, &expected_soft, truth.field);
    let offset = centre.norm().max(truth.hard_iron.norm()) / truth.field;
    let tol = tol_for(&got, offset);
    prop_assert!(d <= tol, "{:?}: {d:e} > {tol:e}", got.model);
    Ok(())
}

/// The noisy statement: fit(moved cloud) = moved fit(cloud), field unchanged.
fn check_equivariant(
    fit: Fit,
    cloud: &[Vector3<f64>],
    r: &Rotation3<f64>,
    t: &Vector3<f64>,
) -> Result<(), TestCaseError> {
    let before = run(fit, cloud)?;
    let after = run(fit, &moved(cloud, r, t))?;
    let rm = r.matrix();
    let expected_soft = rm * before.soft_iron * rm.transpose();
    let centre = r * before.hard_iron + t;
    let d = distance(&after, &centre, &expected_soft, before.raw_field_strength);
    let offset = centre.norm().max(before.hard_iron.norm()) / before.raw_field_strength;
    let tol = tol_for(&after, offset);
    prop_assert!(d <= tol, "{:?}: {d:e} > {tol:e}", after.model);
    // The quality figure moves with it (same residuals, up to the same rounding).
    prop_assert!(
        (after.fit_error_percent - before.fit_error_percent).abs()
            <= tol * 100.0 + 1e-6 * before.fit_error_percent,
        "fit error {} → {}",
        before.fit_error_percent,
        after.fit_error_percent
    );
    Ok(())
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn noise_free_fits_recover_the_moved_truth(
        general in truth(false, false),
        aligned in truth(true, false),
        sphere in truth(false, true),
        r in rotation(),
        r_axes in axis_rotation(),
        t in vector(150.0),
    ) {
        check_truth(fit_ten, &general, &r, &t)?;
        check_truth(fit_ellipsoid, &general, &r, &t)?;
        check_truth(fit_seven, &aligned, &r_axes, &t)?;
        check_truth(fit_four, &sphere, &r, &t)?;
    }

    #[test]
    fn noisy_fits_move_with_the_cloud(
        general in truth(false, false),
        aligned in truth(true, false),
        sphere in truth(false, true),
        r in rotation(),
        r_axes in axis_rotation(),
        t in vector(150.0),
        seed in any::<u64>(),
    ) {
        let n = |truth: &Truth| noise(seed, SIGMA * truth.field);
        check_equivariant(fit_ellipsoid, &general.cloud(&n(&general)), &r, &t)?;
        check_equivariant(fit_seven, &aligned.cloud(&n(&aligned)), &r_axes, &t)?;
        check_equivariant(fit_four, &sphere.cloud(&n(&sphere)), &r, &t)?;
        // Translation alone leaves the 10-element problem unchanged (it centres the points on
        // their mean); under rotation its constraint is not invariant: second order in the noise.
        let cloud = general.cloud(&n(&general));
        check_equivariant(fit_ten, &cloud, &Rotation3::identity(), &t)?;
        let before = run(fit_ten, &cloud)?;
        let after = run(fit_ten, &moved(&cloud, &r, &t))?;
        let rm = r.matrix();
        let d = distance(&after, &(r * before.hard_iron + t), &(rm * before.soft_iron * rm.transpose()), before.raw_field_strength);
        prop_assert!(d <= 10.0 * SIGMA * SIGMA, "10-element under rotation: {d:e}");
    }
}
