//! Quality numbers against independent definitions: NXP's fit error recomputed from the
//! residuals, the Jacobian covariance against Monte-Carlo scatter, the field plausibility range.

use imulab_core::calibration::{
    FieldCheck, RobustLoss, RobustOptions, check_field_strength_ut, fit_four, fit_ten, refine,
};
use imulab_core::sim::Prng;
use nalgebra::{Matrix3, Vector3};

fn noisy_ellipsoid(seed: u64, n: usize, noise: f64) -> Vec<Vector3<f64>> {
    let mut rng = Prng::new(seed);
    let soft_inv = Matrix3::new(1.1, 0.06, -0.04, 0.06, 0.92, 0.05, -0.04, 0.05, 1.02)
        .try_inverse()
        .expect("invertible");
    (0..n)
        .map(|_| {
            let d = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
            let e = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * noise;
            soft_inv * d * 49.0 + Vector3::new(12.0, -25.0, 31.0) + e
        })
        .collect()
}

#[test]
fn nxp_four_element_fit_error_matches_its_definition() {
    // 4-element: the linear system's residual is |m − V|² − B², so NXP's
    // 100·√(E/M)/(2B²) can be recomputed from the result alone, in raw units.
    let pts = noisy_ellipsoid(1, 500, 0.5);
    let c = fit_four(&pts).expect("fit");
    let b2 = c.field_strength * c.field_strength;
    let e: f64 = pts
        .iter()
        .map(|m| ((m - c.hard_iron).norm_squared() - b2).powi(2))
        .sum();
    let expected = 100.0 * (e / pts.len() as f64).sqrt() / (2.0 * b2);
    assert!(
        (c.fit_error_percent - expected).abs() < 1e-9 * expected.max(1.0),
        "{} vs {expected}",
        c.fit_error_percent
    );
    // The 10-element fit error is ~ noise/B on a clean ellipsoid and far below the 4-element's
    // (which sees the soft iron as error).
    let t = fit_ten(&pts).expect("fit");
    println!(
        "fit error 4: {:.3} %, 10: {:.3} %",
        c.fit_error_percent, t.fit_error_percent
    );
    assert!(t.fit_error_percent < 0.5 * c.fit_error_percent);
    assert!(t.fit_error_percent > 0.3 && t.fit_error_percent < 3.0);
}

#[test]
fn covariance_matches_monte_carlo_scatter() {
    let opts = RobustOptions {
        loss: RobustLoss::None,
        ..RobustOptions::default()
    };
    let mut estimates = Vec::new();
    let mut predicted = Vec::new();
    for seed in 0..40 {
        let pts = noisy_ellipsoid(100 + seed, 400, 1.0);
        let init = fit_ten(&pts).expect("fit");
        let r = refine(&pts, &init, &opts).expect("refine");
        estimates.push(r.calibration.hard_iron);
        predicted.push(r.uncertainty.hard_iron_sigma);
    }
    let n = estimates.len() as f64;
    let mean: Vector3<f64> = estimates.iter().sum::<Vector3<f64>>() / n;
    for k in 0..3 {
        let sd = (estimates
            .iter()
            .map(|e| (e[k] - mean[k]).powi(2))
            .sum::<f64>()
            / (n - 1.0))
            .sqrt();
        let pred = predicted.iter().map(|p| p[k]).sum::<f64>() / n;
        println!("axis {k}: Monte-Carlo sd {sd:.4} µT, predicted {pred:.4} µT");
        assert!(
            sd / pred > 0.6 && sd / pred < 1.6,
            "axis {k}: {sd} vs {pred}"
        );
    }
}

#[test]
fn field_strength_plausibility() {
    assert_eq!(check_field_strength_ut(49.0), FieldCheck::Plausible);
    assert_eq!(check_field_strength_ut(22.0), FieldCheck::Plausible);
    assert_eq!(check_field_strength_ut(67.0), FieldCheck::Plausible);
    assert_eq!(check_field_strength_ut(0.49), FieldCheck::TooWeak);
    assert_eq!(check_field_strength_ut(490.0), FieldCheck::TooStrong);
    assert_eq!(check_field_strength_ut(f64::NAN), FieldCheck::Invalid);
}
