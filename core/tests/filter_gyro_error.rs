//! The gyro error model's Kalman update against the textbook equations, computed here with
//! nalgebra's general matrices: `S = H·P·Hᵀ + r·I`, `K = P·Hᵀ·S⁻¹`, `θ⁺ = θ + K·e`,
//! `P⁺ = P − K·H·P`, for one, two and three measurements at once.

use imulab_core::filter::gyro_error::{GYRO_ERROR_PARAMS, GyroErrorEstimate};
use imulab_core::sim::Prng;
use nalgebra::{DMatrix, DVector};

const N: usize = GYRO_ERROR_PARAMS;

/// A full estimate with a dense, well-conditioned covariance `A·Aᵀ/N + 10⁻⁶·I` and a non-zero
/// state, from the PRNG.
fn estimate(rng: &mut Prng) -> GyroErrorEstimate {
    let mut est = GyroErrorEstimate::new(0.01, 0.01).with_accel_bias(0.01, 1.0);
    assert_eq!(est.states, N);
    let a = DMatrix::from_fn(N, N, |_, _| rng.normal() * 1e-2);
    let p = &a * a.transpose() / N as f64 + DMatrix::identity(N, N) * 1e-6;
    for i in 0..N {
        est.theta[i] = rng.normal() * 1e-3;
        for j in 0..N {
            est.covariance[i][j] = p[(i, j)];
        }
    }
    est
}

fn check_update<const K: usize>(seed: u64) {
    let mut rng = Prng::new(seed);
    let mut est = estimate(&mut rng);
    let h: [[f64; N]; K] = std::array::from_fn(|_| std::array::from_fn(|_| rng.normal()));
    let e: [f64; K] = std::array::from_fn(|_| rng.normal() * 1e-3);
    let r = 2e-5;
    // The textbook update.
    let p = DMatrix::from_fn(N, N, |i, j| est.covariance[i][j]);
    let hm = DMatrix::from_fn(K, N, |k, j| h[k][j]);
    let s = &hm * &p * hm.transpose() + DMatrix::identity(K, K) * r;
    let gain = &p * hm.transpose() * s.try_inverse().expect("S is positive definite");
    let theta = DVector::from_column_slice(&est.theta) + &gain * DVector::from_column_slice(&e);
    let p_after = &p - &gain * &hm * &p;
    let bias_gain = est
        .update::<K>(&h, &e, r, 1.0, 1.0)
        .expect("a regular update");
    let scale_theta = theta.amax();
    for i in 0..N {
        assert!(
            (est.theta[i] - theta[i]).abs() < 1e-12 * scale_theta,
            "K = {K}, θ[{i}]: {} vs {}",
            est.theta[i],
            theta[i]
        );
        for j in 0..N {
            assert!(
                (est.covariance[i][j] - p_after[(i, j)]).abs() < 1e-12 * p.amax(),
                "K = {K}, P[{i}][{j}]: {} vs {}",
                est.covariance[i][j],
                p_after[(i, j)]
            );
        }
    }
    for (i, row) in bias_gain.iter().enumerate() {
        for (k, g) in row.iter().enumerate() {
            assert!(
                (g - gain[(i, k)]).abs() < 1e-12 * gain.amax(),
                "K = {K}, gain[{i}][{k}]"
            );
        }
    }
}

#[test]
fn the_update_is_the_textbook_kalman_update_for_one_two_and_three_measurements() {
    for seed in 0..5 {
        check_update::<1>(seed);
        check_update::<2>(100 + seed);
        check_update::<3>(200 + seed);
    }
}
