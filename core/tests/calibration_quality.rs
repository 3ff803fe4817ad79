//! Quality numbers against independent definitions: NXP's fit error recomputed from the
//! residuals for every model, the reported standard deviations of hard iron, soft iron and
//! field strength against Monte-Carlo scatter, the coverage metrics against `MotionCal`'s
//! published algorithm on fixed clouds, the field plausibility range.

use imulab_core::calibration::{
    FieldCheck, MagCalibration, RobustLoss, RobustOptions, check_field_strength_ut, coverage,
    fit_ellipsoid, fit_four, fit_seven, fit_ten, refine,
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
    // Noise of 0.5 µT per axis on a 49 µT field: |m|² − B² ≈ 2·B·(radial noise), so the fit
    // error is about 100·0.5/49 ≈ 1.0 % (measured 0.95 %).
    assert!(
        (0.8..1.25).contains(&t.fit_error_percent),
        "{}",
        t.fit_error_percent
    );
}

/// NXP's fit error `100·√(E/M)/(2B²)` recomputed from a calibration and the points alone:
/// the algebraic residual of the fitted quadric at a reading is, up to one overall factor that
/// cancels in the ratio, `|soft_iron·(m − hard_iron)|² − B²` (the quadric
/// `(m − V)ᵀA(m − V) − B²` with `A = soft_ironᵀ·soft_iron`).
fn fit_error_from_definition(cal: &MagCalibration, points: &[Vector3<f64>]) -> f64 {
    let b2 = cal.field_strength * cal.field_strength;
    let e: f64 = points
        .iter()
        .map(|m| (cal.apply(m).norm_squared() - b2).powi(2))
        .sum();
    100.0 * (e / points.len() as f64).sqrt() / (2.0 * b2)
}

#[test]
fn every_models_fit_error_matches_nxps_definition() {
    let pts = noisy_ellipsoid(7, 600, 0.8);
    let opts = RobustOptions {
        loss: RobustLoss::None,
        ..RobustOptions::default()
    };
    let ten = fit_ten(&pts).expect("fit");
    let fits = [
        ("4-element", fit_four(&pts).expect("fit")),
        ("7-element", fit_seven(&pts).expect("fit")),
        ("10-element", ten.clone()),
        ("ellipsoid", fit_ellipsoid(&pts).expect("fit")),
        (
            "refined 10-element",
            refine(&pts, &ten, &opts).expect("refine").calibration,
        ),
    ];
    for (name, cal) in fits {
        let expected = fit_error_from_definition(&cal, &pts);
        println!(
            "{name}: {:.6} % (definition {expected:.6} %)",
            cal.fit_error_percent
        );
        assert!(
            (cal.fit_error_percent - expected).abs() < 1e-9 * expected,
            "{name}: reported {} %, definition {expected} %",
            cal.fit_error_percent
        );
    }
}

/// Relative standard deviation of the sample standard deviation of `n` normal draws is about
/// `1/√(2(n−1))`: 5 % for 200 fits, so ±20 % is four of those.
const MONTE_CARLO_FITS: u64 = 200;

fn sample_sd(values: &[f64]) -> f64 {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Mean of the predicted standard deviations against the scatter of the estimates.
fn assert_sigma_matches(name: &str, estimates: &[f64], predicted: &[f64]) {
    let sd = sample_sd(estimates);
    let pred = predicted.iter().sum::<f64>() / predicted.len() as f64;
    println!("{name}: Monte-Carlo sd {sd:.5}, predicted {pred:.5}");
    assert!(
        (0.8..1.2).contains(&(sd / pred)),
        "{name}: Monte-Carlo sd {sd} against the reported {pred} (ratio {})",
        sd / pred
    );
}

#[test]
fn reported_sigmas_match_the_monte_carlo_scatter_within_20_percent() {
    let opts = RobustOptions {
        loss: RobustLoss::None,
        ..RobustOptions::default()
    };
    // Hard iron (3), W = soft_iron/B in its 6 free entries, and B: estimate and reported sigma
    // of each, per fit.
    let w_entries = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    let mut estimates = vec![Vec::new(); 10];
    let mut predicted = vec![Vec::new(); 10];
    for seed in 0..MONTE_CARLO_FITS {
        let pts = noisy_ellipsoid(100 + seed, 400, 1.0);
        let init = fit_ten(&pts).expect("fit");
        let r = refine(&pts, &init, &opts).expect("refine");
        let cal = &r.calibration;
        let w = cal.soft_iron / cal.field_strength;
        for k in 0..3 {
            estimates[k].push(cal.hard_iron[k]);
            predicted[k].push(r.uncertainty.hard_iron_sigma[k]);
        }
        for (k, &(i, j)) in w_entries.iter().enumerate() {
            estimates[3 + k].push(w[(i, j)]);
            predicted[3 + k].push(r.uncertainty.covariance[(3 + k, 3 + k)].max(0.0).sqrt());
        }
        estimates[9].push(cal.field_strength);
        predicted[9].push(r.uncertainty.field_strength_sigma);
    }
    let names = [
        "hard iron x",
        "hard iron y",
        "hard iron z",
        "W xx",
        "W xy",
        "W xz",
        "W yy",
        "W yz",
        "W zz",
        "field strength",
    ];
    for (k, name) in names.iter().enumerate() {
        assert_sigma_matches(name, &estimates[k], &predicted[k]);
    }
}

/// One cloud of `core/tests/motioncal_quality.json`.
#[derive(serde::Deserialize)]
struct OracleCloud {
    name: String,
    points: Vec<[f64; 3]>,
    gaps_percent: f64,
    variance_percent: f64,
    wobble_percent: f64,
    region_counts: Vec<u32>,
}

#[derive(serde::Deserialize)]
struct Oracle {
    clouds: Vec<OracleCloud>,
}

#[test]
fn coverage_matches_motioncals_algorithm_on_fixed_clouds() {
    // Written by benches/motioncal/quality_oracle.py from MotionCal's quality.c, independently
    // of calibration::quality: a full sphere, half a sphere, a sparse cloud, a cloud with its
    // hard iron left in, an equatorial band and a cloud in counts with an octant missing.
    let oracle: Oracle = serde_json::from_str(include_str!("motioncal_quality.json"))
        .expect("the oracle file is JSON");
    assert_eq!(oracle.clouds.len(), 6);
    for cloud in &oracle.clouds {
        let points: Vec<Vector3<f64>> = cloud.points.iter().map(|p| Vector3::from(*p)).collect();
        let c = coverage(&points);
        let name = &cloud.name;
        assert_eq!(c.count, points.len(), "{name}");
        assert_eq!(
            c.region_counts.to_vec(),
            cloud.region_counts,
            "{name}: regions"
        );
        for (what, ours, theirs) in [
            ("gaps", c.gaps_percent, cloud.gaps_percent),
            ("variance", c.variance_percent, cloud.variance_percent),
            ("wobble", c.wobble_percent, cloud.wobble_percent),
        ] {
            assert!(
                (ours - theirs).abs() <= 1e-9 * theirs.abs().max(1.0),
                "{name}: {what} {ours} against MotionCal's {theirs}"
            );
        }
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

#[test]
fn the_refinement_uses_every_reading_up_to_8192_and_converges_in_few_iterations() {
    // Up to 8,192 readings every one is used, so the reported σ falls as 1/√N: 6,000 readings
    // pin the hard iron √2 times better than 3,000 from the same distribution (the estimate of
    // σ itself scatters by about 1 %). Levenberg–Marquardt from the algebraic 10-element fit,
    // already near the minimum, converges quadratically: a handful of iterations, not the 50
    // allowed.
    let opts = RobustOptions {
        loss: RobustLoss::None,
        ..RobustOptions::default()
    };
    let sigma = |n: usize| {
        let pts = noisy_ellipsoid(40 + n as u64, n, 1.0);
        let r = refine(&pts, &fit_ten(&pts).expect("fit"), &opts).expect("refine");
        println!(
            "{n} readings: hard-iron σ {:?}, {} iterations",
            r.uncertainty.hard_iron_sigma.as_slice(),
            r.iterations
        );
        assert!(
            r.iterations <= 10,
            "{n} readings: {} iterations",
            r.iterations
        );
        r.uncertainty.hard_iron_sigma
    };
    let ratio = sigma(3000).component_div(&sigma(6000));
    for k in 0..3 {
        assert!(
            (ratio[k] / 2_f64.sqrt() - 1.0).abs() < 0.08,
            "axis {k}: σ(3000)/σ(6000) = {}",
            ratio[k]
        );
    }
}
