//! The attitude filter's steps against the Kalman equations computed with nalgebra.

use super::*;
use crate::filter::imulab::ImulabParams;
use nalgebra::{DMatrix, UnitQuaternion};

/// A symmetric positive definite `DIM × DIM` covariance with every entry non-zero.
fn covariance() -> SMatrix<f64, DIM, DIM> {
    let a = SMatrix::<f64, DIM, DIM>::from_fn(|i, j| {
        let x = (i * DIM + j) as f64;
        (0.37 * x).sin() + 0.1 * (1.3 * x).cos()
    });
    a * a.transpose() * 1e-3 + SMatrix::identity() * 1e-4
}

/// The Schmidt–Kalman update by its definition, in the Joseph form: the gain `K = P·Hᵀ·S⁻¹`
/// with the rows of the states not in `gains` zeroed, `P' = (I − K·H)·P·(I − K·H)ᵀ +
/// K·R·Kᵀ` over the first `d` states; `H` selects `n` states from `first`.
fn schmidt(
    p: &SMatrix<f64, DIM, DIM>,
    d: usize,
    first: usize,
    n: usize,
    r: f64,
    gains: &[usize],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let p = DMatrix::from_fn(d, d, |i, j| p[(i, j)]);
    let h = DMatrix::from_fn(n, d, |i, j| if j == first + i { 1.0 } else { 0.0 });
    let rm = DMatrix::identity(n, n) * r;
    let s = &h * &p * h.transpose() + &rm;
    let mut k = &p * h.transpose() * s.try_inverse().expect("S invertible");
    for i in (0..d).filter(|i| !gains.contains(i)) {
        k.row_mut(i).fill(0.0);
    }
    let ikh = DMatrix::identity(d, d) - &k * &h;
    (&ikh * &p * ikh.transpose() + &k * &rm * k.transpose(), k)
}

/// Runs the update under test on `p` with the gain `k` (`d × n`, padded to `DIM` rows).
fn gain_rows<const N: usize>(k: &DMatrix<f64>) -> [[f64; N]; DIM] {
    std::array::from_fn(|i| std::array::from_fn(|n| if i < k.nrows() { k[(i, n)] } else { 0.0 }))
}

fn assert_matches(
    got: &SMatrix<f64, DIM, DIM>,
    want: &DMatrix<f64>,
    before: &SMatrix<f64, DIM, DIM>,
) {
    let d = want.nrows();
    for i in 0..DIM {
        for j in 0..DIM {
            let expected = if i < d && j < d {
                want[(i, j)]
            } else {
                before[(i, j)]
            };
            assert!(
                (got[(i, j)] - expected).abs() < 1e-15,
                "({i}, {j}): {} against {expected}",
                got[(i, j)]
            );
            assert_eq!(
                got[(i, j)].to_bits(),
                got[(j, i)].to_bits(),
                "symmetric at ({i}, {j})"
            );
        }
    }
}

#[test]
fn covariance_updates_are_the_schmidt_kalman_update_for_every_gain_structure() {
    let p0 = covariance();
    let r = 2e-4;
    let mut f = Imulab::new(ImulabParams::default()).expect("defaults are valid");
    // The tilt update (H selects states 0 and 1): tilt alone, tilt and bias, all states;
    // gain rows not first (tilt and scale, bias held).
    let cases: [(usize, &[usize]); 5] = [
        (6, &[0, 1, 2]),
        (6, &[0, 1, 2, 3, 4, 5]),
        (9, &[0, 1, 2, 3, 4, 5]),
        (9, &[0, 1, 2, 3, 4, 5, 6, 7, 8]),
        (9, &[0, 1, 2, 6, 7, 8]),
    ];
    for (case, (d, gains)) in cases.into_iter().enumerate() {
        let (want, k) = schmidt(&p0, d, 0, 2, r, gains);
        let k = gain_rows::<2>(&k);
        f.state.covariance = p0;
        match case {
            0 => f.covariance_update::<2, 6, 3>(&k, 0),
            1 => f.covariance_update::<2, 6, 6>(&k, 0),
            2 => f.covariance_update::<2, 9, 6>(&k, 0),
            3 => f.covariance_update::<2, 9, 9>(&k, 0),
            _ => {
                let rows = std::array::from_fn(|i| gains.contains(&i));
                f.covariance_update_rows::<2, 9>(&k, 0, &rows);
            }
        }
        assert_matches(&f.state.covariance, &want, &p0);
    }
    // The rest update (H selects the bias, states 3..6), every state learning.
    for d in [6, 9] {
        let gains: Vec<usize> = (0..d).collect();
        let (want, k) = schmidt(&p0, d, 3, 3, r, &gains);
        let k = gain_rows::<3>(&k);
        f.state.covariance = p0;
        if d == 6 {
            f.covariance_update::<3, 6, 6>(&k, 3);
        } else {
            f.covariance_update::<3, 9, 9>(&k, 3);
        }
        assert_matches(&f.state.covariance, &want, &p0);
    }
}

/// `Φ` of the error states over the first `d`: `[[I, −R·dt, −R·diag(ω)·dt], [0, I, 0],
/// [0, 0, I]]` (φ̇ = −R·δb − R·diag(ω)·δk).
fn transition(r: &Matrix3<f64>, w: &Vector3<f64>, dt: f64, d: usize) -> DMatrix<f64> {
    let mut phi = DMatrix::identity(d, d);
    for i in 0..3 {
        for j in 0..3 {
            phi[(i, j + 3)] = -r[(i, j)] * dt;
            if d > 6 {
                phi[(i, j + 6)] = -r[(i, j)] * w[j] * dt;
            }
        }
    }
    phi
}

fn tilted() -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(0.3, -0.4, 1.1)
}

#[test]
fn covariance_propagation_is_phi_p_phi_transposed_plus_the_process_noise() {
    let params = ImulabParams {
        gyro_noise_rad_per_s_sqrt_hz: 0.02,
        bias_walk_rad_per_s_sqrt_s: 3e-3,
        gyro_scale_walk_per_sqrt_s: 5e-3,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(params).expect("valid");
    let (w, dt) = (Vector3::new(0.7, -1.3, 2.1), 0.01);
    let q = [
        params.gyro_noise_rad_per_s_sqrt_hz.powi(2) * dt,
        params.bias_walk_rad_per_s_sqrt_s.powi(2) * dt,
        params.gyro_scale_walk_per_sqrt_s.powi(2) * dt,
    ];
    for d in [6, 9] {
        let p0 = covariance();
        f.state.covariance = p0;
        f.state.q6 = tilted();
        let r = *tilted().to_rotation_matrix().matrix();
        let r_dt = if d == 6 {
            f.propagate::<6>(&w, dt)
        } else {
            f.propagate::<9>(&w, dt)
        };
        assert!((r_dt - r * dt).norm() < 1e-16, "returns R·dt");
        let phi = transition(&r, &w, dt, d);
        let pd = DMatrix::from_fn(d, d, |i, j| p0[(i, j)]);
        let qd = DMatrix::from_fn(d, d, |i, j| if i == j { q[i / 3] } else { 0.0 });
        let want = &phi * pd * phi.transpose() + qd;
        assert_matches(&f.state.covariance, &want, &p0);
    }
}

/// A 6D filter with the gyro scale states on (9 error states), and its parameters.
fn with_scale_states() -> (ImulabParams, Imulab) {
    let params = ImulabParams {
        gyro_scale_sigma_init: 0.01,
        use_mag: false,
        ..ImulabParams::default()
    };
    (params, Imulab::new(params).expect("valid"))
}

#[test]
fn prediction_turns_by_the_bias_and_scale_corrected_rate() {
    let (_, mut f) = with_scale_states();
    let (gyro, dt) = (Vector3::new(0.9, -0.4, 1.7), 0.02);
    let (b, k) = (
        Vector3::new(0.01, -0.02, 0.005),
        Vector3::new(0.01, -0.015, 0.02),
    );
    for scale_states in [false, true] {
        f.state.q6 = tilted();
        f.state.covariance = covariance();
        f.state.bias_rad_per_s = b;
        f.state.gyro_scale_error = k;
        f.state.scale_states = scale_states;
        let (_, w) = f.predict(&gyro, dt);
        // The gyro reads (1 + k)·ω + b (k only with the scale states).
        let want_w = if scale_states {
            Vector3::from_fn(|i, _| (gyro[i] - b[i]) / (1.0 + k[i]))
        } else {
            gyro - b
        };
        assert!((w - want_w).norm() < 1e-15, "{w} against {want_w}");
        let want_q = tilted() * UnitQuaternion::from_scaled_axis(want_w * dt);
        assert!(f.state.q6.angle_to(&want_q) < 1e-14);
    }
    // With the gyro error matrix: the gyro reads ω + b + M·ω, so ω ≈ ω_m − b − M·ω_m.
    let m = Matrix3::new(0.01, -0.02, 0.003, 0.015, -0.01, 0.02, -0.004, 0.012, 0.008);
    f.state.scale_states = false;
    f.state.q6 = tilted();
    f.state.gyro_error = crate::filter::gyro_error::GyroErrorEstimate::new(0.01, 0.01);
    for j in 0..3 {
        for i in 0..3 {
            f.state.gyro_error.theta[3 + 3 * j + i] = m[(i, j)];
        }
    }
    let (_, w) = f.predict(&gyro, dt);
    let want_w = gyro - b - m * gyro;
    assert!((w - want_w).norm() < 1e-15, "{w} against {want_w}");
    let want_q = tilted() * UnitQuaternion::from_scaled_axis(want_w * dt);
    assert!(f.state.q6.angle_to(&want_q) < 1e-14);
}

#[test]
fn tilt_update_is_the_kalman_update_with_the_gains_its_structure_allows() {
    let params = ImulabParams {
        gyro_scale_sigma_init: 0.01,
        bias_clip_rad_per_s: 1.0,
        gyro_scale_clip: 0.5,
        use_mag: false,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(params).expect("valid");
    let (z, r) = ([0.012, -0.007], 3e-4);
    let (b, k0) = (
        Vector3::new(0.01, -0.02, 0.005),
        Vector3::new(0.01, -0.015, 0.02),
    );
    // (D, LEARN_BIAS, learn_scale) and the states that learn.
    let cases: [(usize, bool, bool, &[usize]); 6] = [
        (6, false, false, &[0, 1, 2]),
        (6, true, false, &[0, 1, 2, 3, 4, 5]),
        (9, false, false, &[0, 1, 2]),
        (9, true, false, &[0, 1, 2, 3, 4, 5]),
        (9, true, true, &[0, 1, 2, 3, 4, 5, 6, 7, 8]),
        (9, false, true, &[0, 1, 2, 6, 7, 8]),
    ];
    for (d, learn_bias, learn_scale, gains) in cases {
        let p0 = covariance();
        f.state.covariance = p0;
        f.state.q6 = tilted();
        f.state.bias_rad_per_s = b;
        f.state.gyro_scale_error = k0;
        f.state.bias_lp.heading_corrections_rad = 0.0;
        let x = match (d, learn_bias) {
            (6, false) => f.tilt_update::<6, false>(z, r, learn_scale),
            (6, true) => f.tilt_update::<6, true>(z, r, learn_scale),
            (_, false) => f.tilt_update::<9, false>(z, r, learn_scale),
            (_, true) => f.tilt_update::<9, true>(z, r, learn_scale),
        }
        .expect("a usable innovation covariance");
        let (want, kg) = schmidt(&p0, d, 0, 2, r, gains);
        let xs: Vec<f64> = (0..d)
            .map(|i| kg[(i, 0)] * z[0] + kg[(i, 1)] * z[1])
            .collect();
        for i in 0..3 {
            assert!(
                (x[i] - xs[i]).abs() < 1e-15,
                "{d} {gains:?}: correction {i}"
            );
        }
        assert_matches(&f.state.covariance, &want, &p0);
        // The correction: q ← exp(−φ̂)·q, b ← b − δb̂, k ← k − δk̂ (k only with D = 9).
        let want_q =
            UnitQuaternion::from_scaled_axis(-Vector3::new(xs[0], xs[1], xs[2])) * tilted();
        assert!(f.state.q6.angle_to(&want_q) < 1e-14);
        for i in 0..3 {
            assert!((f.state.bias_rad_per_s[i] - (b[i] - xs[i + 3])).abs() < 1e-16);
            let want_k = if d > 6 { k0[i] - xs[i + 6] } else { k0[i] };
            assert!((f.state.gyro_scale_error[i] - want_k).abs() < 1e-16);
        }
        assert!((f.state.bias_lp.heading_corrections_rad - xs[2]).abs() < 1e-16);
    }
    // No usable innovation covariance: nothing changes.
    for (p00, r) in [(0.0, 0.0), (f64::NAN, 1e-4), (f64::INFINITY, 1e-4)] {
        f.state.covariance = SMatrix::identity() * 1e-3;
        f.state.covariance[(0, 0)] = p00;
        let before = f.state.q6;
        assert!(
            f.tilt_update::<6, true>(z, r, false).is_none(),
            "P₀₀ {p00}, r {r}"
        );
        assert_eq!(f.state.q6, before);
    }
}

#[test]
fn corrections_are_clipped_and_their_heading_part_counted_against_the_6d_heading() {
    let (params, mut f) = with_scale_states();
    let (bclip, kclip) = (params.bias_clip_rad_per_s, params.gyro_scale_clip);
    f.state.q6 = UnitQuaternion::identity();
    let mut x = [0.0; DIM];
    x[2] = 0.01;
    (x[3], x[4], x[5]) = (-1.0, 1.0, 0.5 * bclip);
    (x[6], x[7], x[8]) = (-1.0, 1.0, 0.5 * kclip);
    f.apply::<9>(&x);
    // The 6D heading turns by −x₂ about the vertical; the sum counts what it turned.
    let (_, _, yaw) = f.state.q6.euler_angles();
    assert!((yaw + 0.01).abs() < 1e-15, "yaw {yaw}");
    assert!((f.state.bias_lp.heading_corrections_rad + yaw).abs() < 1e-15);
    assert_eq!(
        f.state.bias_rad_per_s,
        Vector3::new(bclip, -bclip, -0.5 * bclip)
    );
    assert_eq!(
        f.state.gyro_scale_error,
        Vector3::new(kclip, -kclip, -0.5 * kclip)
    );
}

#[test]
fn rest_update_is_the_kalman_update_of_the_bias_measured_as_the_gyro() {
    let params = ImulabParams {
        gyro_scale_sigma_init: 0.01,
        rest_bias_noise_rad_per_s_sqrt_hz: 0.02,
        use_mag: false,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(params).expect("valid");
    let (gyro, dt) = (Vector3::new(0.004, -0.006, 0.002), 0.01);
    let b = Vector3::new(0.001, 0.002, -0.003);
    let r = params.rest_bias_noise_rad_per_s_sqrt_hz.powi(2) / dt;
    for d in [6, 9] {
        let p0 = covariance();
        f.state.covariance = p0;
        f.state.q6 = tilted();
        f.state.bias_rad_per_s = b;
        f.state.gyro_scale_error = Vector3::zeros();
        f.state.scale_states = d == 9;
        f.rest_bias_update(&gyro, dt);
        let gains: Vec<usize> = (0..d).collect();
        let (want, k) = schmidt(&p0, d, 3, 3, r, &gains);
        assert_matches(&f.state.covariance, &want, &p0);
        // The measurement: the gyro reads the bias at rest, innovation b̂ − ω.
        let z = nalgebra::DVector::from_fn(3, |i, _| b[i] - gyro[i]);
        let x = &k * z;
        let want_q = UnitQuaternion::from_scaled_axis(-Vector3::new(x[0], x[1], x[2])) * tilted();
        assert!(f.state.q6.angle_to(&want_q) < 1e-14);
        for i in 0..3 {
            assert!((f.state.bias_rad_per_s[i] - (b[i] - x[i + 3])).abs() < 1e-16);
            if d == 9 {
                assert!((f.state.gyro_scale_error[i] + x[i + 6]).abs() < 1e-16);
            }
        }
        // The bias moves toward the gyro's reading.
        assert!((f.state.bias_rad_per_s - gyro).norm() < (b - gyro).norm());
    }
    // A step so short that the measurement's variance overflows: no update.
    let p0 = covariance();
    f.state.covariance = p0;
    f.rest_bias_update(&gyro, 1e-316);
    assert_eq!(f.state.covariance, p0);
}

#[test]
fn a_bias_update_elsewhere_moves_the_other_states_correlations_with_the_bias() {
    // P_xb ← P_xb − P_xb·H_bᵀ·K_bᵀ for every state x outside the bias; the rest unchanged.
    let hb = [[0.3, -0.2, 0.9], [1.1, 0.4, -0.5]];
    let gain = [[0.2, -0.1], [0.05, 0.3], [-0.4, 0.15]];
    for dim in [6, 9] {
        let p0 = covariance();
        let mut p = p0;
        consider_bias_update::<2>(&mut p, dim, &hb, &gain);
        let h = nalgebra::SMatrix::<f64, 2, 3>::from_fn(|i, j| hb[i][j]);
        let k = nalgebra::SMatrix::<f64, 3, 2>::from_fn(|i, j| gain[i][j]);
        for i in 0..DIM {
            let row = nalgebra::RowVector3::new(p0[(i, 3)], p0[(i, 4)], p0[(i, 5)]);
            let moved = row - row * h.transpose() * k.transpose();
            for j in 0..DIM {
                let bias_col = (3..6).contains(&j);
                let other = i < dim && !(3..6).contains(&i);
                let want = if bias_col && other {
                    moved[j - 3]
                } else if (3..6).contains(&i) && j < dim && !bias_col {
                    let row = nalgebra::RowVector3::new(p0[(j, 3)], p0[(j, 4)], p0[(j, 5)]);
                    (row - row * h.transpose() * k.transpose())[i - 3]
                } else {
                    p0[(i, j)]
                };
                assert!((p[(i, j)] - want).abs() < 1e-16, "{dim}: ({i}, {j})");
            }
        }
    }
}

#[test]
fn accel_update_weighs_the_tilt_by_its_noise_inflated_by_norm_rate_rest_and_linear_acceleration() {
    let params = ImulabParams {
        use_mag: false,
        accel_noise_linacc_secs: 0.3,
        accel_norm_scale_m_per_s2: 2.0,
        accel_rate_scale_rad_per_s: 1.5,
        accel_spike_clip_sigmas: 0.0,
        ..ImulabParams::default()
    };
    let g = crate::STANDARD_GRAVITY_M_PER_S2;
    let (dt, tau) = (0.01, params.accel_lp_tau_secs);
    let (a1, a2) = (Vector3::new(0.5, -0.3, -g), Vector3::new(-0.4, 0.8, -9.6));
    let gyro = Vector3::new(0.3, -0.2, 0.5);
    let b = Vector3::new(0.01, 0.02, -0.01);
    for rest in [false, true] {
        let mut f = Imulab::new(params).expect("valid");
        assert!(
            f.state
                .gyro_error
                .accel_bias()
                .iter()
                .all(|b| b.to_bits() == 0)
        );
        f.state.q6 = tilted();
        f.state.covariance = covariance();
        f.state.bias_rad_per_s = b;
        f.state.rest = rest;
        // The low-pass's running mean: the first reading is its output, no deviation.
        f.accel_update(&a1, &gyro, dt);
        assert_eq!(f.state.accel_linacc_power_m2_per_s4.to_bits(), 0);
        // A fresh covariance: the first update may have left the tilt block near zero.
        f.state.covariance = covariance();
        let (p0, q0, pending0) = (f.state.covariance, f.state.q6, f.state.bias_lp.pending_x);
        f.accel_update(&a2, &gyro, dt);
        let (e1, e2) = (q0 * a1, q0 * a2);
        let lp = (e1 + e2) / 2.0;
        assert!((f.state.accel_lp_out_m_per_s2 - lp).norm() < 1e-14);
        // The linear acceleration's power, low-passed with delay τ from zero.
        let h = e2 - lp;
        let power = (1.0 - (-dt / tau).exp()) * (h.x * h.x + h.y * h.y);
        let got = f.state.accel_linacc_power_m2_per_s4;
        assert!((got - power).abs() < 1e-12 * power, "{got} against {power}");
        let var_density = params.accel_noise_rad_sqrt_s.powi(2) + 0.3 * power / (g * g);
        let mut inflation =
            1.0 + ((a2.norm() - g) / 2.0).powi(2) + ((gyro - b).norm() / 1.5).powi(2);
        if rest {
            inflation *= params.accel_rest_factor;
        }
        assert!((f.state.accel_inflation - inflation).abs() < 1e-14);
        let r = var_density / dt * inflation;
        // The bias learns through the gyro error model in motion: a tilt-only gain.
        let (want, k) = schmidt(&p0, 6, 0, 2, r, &[0, 1, 2]);
        assert_matches(&f.state.covariance, &want, &p0);
        // The measurement: the tilt that turns the low-passed direction to the vertical.
        let u = lp / lp.norm();
        let z = [u.y, -u.x];
        let x = Vector3::from_fn(|i, _| k[(i, 0)] * z[0] + k[(i, 1)] * z[1]);
        let want_q = UnitQuaternion::from_scaled_axis(-x) * q0;
        assert!(f.state.q6.angle_to(&want_q) < 1e-14);
        let pending = f.state.bias_lp.pending_x;
        assert!((pending[0] - pending0[0] - x[0]).abs() < 1e-16);
        assert!((pending[1] - pending0[1] - x[1]).abs() < 1e-16);
        // A third reading: the power moves from its last value toward the new deviation's.
        let (a3, q) = (Vector3::new(1.2, 0.3, -9.9), f.state.q6);
        f.accel_update(&a3, &gyro, dt);
        let h = q * a3 - f.state.accel_lp_out_m_per_s2;
        let power = power + (1.0 - (-dt / tau).exp()) * (h.x * h.x + h.y * h.y - power);
        let got = f.state.accel_linacc_power_m2_per_s4;
        assert!((got - power).abs() < 1e-12 * power, "{got} against {power}");
    }
    // The accelerometer's bias, when the gyro error model estimates it, is taken off the
    // reading: a reading `a + β` with the bias `β` updates as `a` without it.
    let beta = [0.2, -0.1, 0.3];
    let run = |with_bias: bool| {
        let mut f = Imulab::new(params).expect("valid");
        f.state.q6 = tilted();
        f.state.covariance = covariance();
        let mut a = a1;
        if with_bias {
            f.state.gyro_error = crate::filter::gyro_error::GyroErrorEstimate::new(0.0, 0.0)
                .with_accel_bias(0.1, 1.0);
            f.state.gyro_error.theta[12..15].copy_from_slice(&beta);
            a += Vector3::from(beta);
        }
        f.accel_update(&a, &gyro, dt);
        (f.state.q6, f.state.covariance)
    };
    let ((q_b, p_b), (q, p)) = (run(true), run(false));
    assert!(q_b.angle_to(&q) < 1e-15);
    assert!((p_b - p).norm() < 1e-18);
    // No direction to measure: no update.
    let mut f = Imulab::new(params).expect("valid");
    f.state.covariance = covariance();
    f.accel_update(&Vector3::zeros(), &gyro, dt);
    assert_eq!(f.state.covariance, covariance());
}

#[test]
fn a_spike_is_pulled_in_to_the_clip_times_the_deviations_winsorised_rms() {
    let params = ImulabParams {
        accel_spike_clip_sigmas: 4.0,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(params).expect("valid");
    let lp_out = Vector3::new(0.1, -0.2, -9.8);
    f.state.accel_lp_out_m_per_s2 = lp_out;
    let dt = 0.01;
    // The first deviation starts the mean square and passes.
    let first = lp_out + Vector3::new(0.0, 2.0, 0.0);
    assert_eq!(f.clip_spike(first, dt), first);
    assert_eq!(
        f.state.accel_deviation_sq_m2_per_s4.to_bits(),
        4f64.to_bits()
    );
    // rms 2 m/s²: the bound is 4·2 = 8 m/s²; a 20 m/s² spike is pulled in to 8 along its
    // direction, and the mean square moves toward 8², not 20².
    let gain = 1.0 - (-dt / ACCEL_DEVIATION_TAU_SECS).exp();
    let d = Vector3::new(12.0, 0.0, -16.0);
    let out = f.clip_spike(lp_out + d, dt);
    assert!((out - (lp_out + d * 0.4)).norm() < 1e-14, "{out}");
    let ms = 4.0 + gain * (64.0 - 4.0);
    assert!((f.state.accel_deviation_sq_m2_per_s4 - ms).abs() < 1e-12);
    // Within the bound: unchanged, and the mean square follows the deviation's square.
    let small = lp_out + Vector3::new(0.0, 0.0, 3.0);
    assert_eq!(f.clip_spike(small, dt), small);
    let ms = ms + gain * (9.0 - ms);
    assert!((f.state.accel_deviation_sq_m2_per_s4 - ms).abs() < 1e-12);
    // A longer step: its own gain.
    let dt2 = 0.05;
    f.clip_spike(small, dt2);
    let ms = ms + (1.0 - (-dt2).exp()) * (9.0 - ms);
    assert!((f.state.accel_deviation_sq_m2_per_s4 - ms).abs() < 1e-12);
    // A step longer than the time constant (a gap within a larger `max_dt_secs`).
    let dt3 = 1.5;
    f.clip_spike(small, dt3);
    let ms = ms + (1.0 - (-dt3).exp()) * (9.0 - ms);
    assert!((f.state.accel_deviation_sq_m2_per_s4 - ms).abs() < 1e-12);
    // Below the floor of 1 m/s² the bound is 4 m/s².
    f.state.accel_deviation_sq_m2_per_s4 = 0.01;
    let d = Vector3::new(0.0, 10.0, 0.0);
    let out = f.clip_spike(lp_out + d, dt2);
    assert!((out - (lp_out + d * 0.4)).norm() < 1e-14, "{out}");
}

/// A rest case: the gyro's jump, the bias's offset, the accelerometer's jump, whether
/// there is an accelerometer reading.
type RestCase = (Vector3<f64>, Vector3<f64>, Vector3<f64>, bool);

#[test]
fn rest_is_declared_once_gyro_and_accelerometer_have_been_steady_for_the_minimum_time() {
    let params = ImulabParams::default();
    let g = crate::STANDARD_GRAVITY_M_PER_S2;
    let deg = std::f64::consts::PI / 180.0;
    let dt = 0.25; // six steps are exactly `rest_min_secs` (1.5 s)
    let b = Vector3::new(0.5, -0.3, 0.2) * deg;
    let gyro = b + Vector3::new(0.5, 0.5, 0.0) * deg; // 0.71 °/s from the bias
    let accel = Vector3::new(0.1, 0.2, -g);
    let steady = |f: &mut Imulab| {
        f.state.bias_rad_per_s = b;
        f.state.gyro_lp_rad_per_s = gyro;
        f.state.accel_lp_m_per_s2 = accel;
    };
    let mut f = Imulab::new(params).expect("valid");
    steady(&mut f);
    for step in 1..=7 {
        f.rest_detect(&gyro, Some(&accel), dt);
        assert_eq!(
            f.state.rest_secs.to_bits(),
            (f64::from(step) * dt).to_bits()
        );
        assert_eq!(f.state.rest, step >= 6, "step {step}");
    }
    // The low-passes: gain 1 − exp(−dt/τ) toward the reading.
    let k = 1.0 - (-dt / params.rest_filter_tau_secs).exp();
    let jump_g = Vector3::new(0.0, 0.0, 1.0 * deg);
    let jump_a = Vector3::new(0.0, 0.2, 0.0);
    f.rest_detect(&(gyro + jump_g), Some(&(accel + jump_a)), dt);
    assert!((f.state.gyro_lp_rad_per_s - (gyro + jump_g * k)).norm() < 1e-15);
    assert!((f.state.accel_lp_m_per_s2 - (accel + jump_a * k)).norm() < 1e-14);
    assert!(f.state.rest, "small changes keep the rest");
    // Each criterion alone ends it: a gyro 3 °/s off its low-pass, a low-passed rate 3 °/s
    // off the bias, an accelerometer 1 m/s² off its low-pass, no accelerometer.
    let cases: [RestCase; 4] = [
        (
            Vector3::new(3.0 * deg, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::zeros(),
            true,
        ),
        (
            Vector3::zeros(),
            Vector3::new(0.0, 3.0 * deg, 0.0),
            Vector3::zeros(),
            true,
        ),
        (
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, 1.0),
            true,
        ),
        (Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), false),
    ];
    for (i, (gyro_jump, bias_off, accel_jump, has_accel)) in cases.into_iter().enumerate() {
        let mut f = Imulab::new(params).expect("valid");
        steady(&mut f);
        for _ in 0..6 {
            f.rest_detect(&gyro, Some(&accel), dt);
        }
        assert!(f.state.rest);
        // Low-passes already at the jumped readings (their deviation is the gyro's or
        // accelerometer's own jump only).
        f.state.bias_rad_per_s = b - bias_off;
        f.state.gyro_lp_rad_per_s = gyro;
        let a = accel + accel_jump;
        f.rest_detect(&(gyro + gyro_jump / (1.0 - k)), has_accel.then_some(&a), dt);
        assert!(!f.state.rest, "case {i}");
        assert_eq!(f.state.rest_secs.to_bits(), 0, "case {i}");
    }
}

#[test]
fn with_the_earth_frame_low_pass_off_each_reading_is_its_own_direction() {
    let params = ImulabParams {
        use_mag: false,
        accel_lp_tau_secs: 0.0,
        ..ImulabParams::default()
    };
    let mut f = Imulab::new(params).expect("valid");
    f.state.q6 = tilted();
    f.state.covariance = covariance();
    let g = crate::STANDARD_GRAVITY_M_PER_S2;
    let readings = [
        Vector3::new(0.5, -0.3, -g),
        Vector3::new(-2.0, 1.5, -9.0),
        Vector3::new(1.0, 3.0, -9.5),
    ];
    for a in readings {
        let q = f.state.q6;
        f.accel_update(&a, &Vector3::zeros(), 0.01);
        let want = q * a;
        let got = f.state.accel_lp_out_m_per_s2;
        assert!((got - want).norm() < 1e-12, "{got} against {want}");
    }
}
