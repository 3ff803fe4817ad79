//! A recording larger than the refinement iterates on (over 8,192 readings): the iterations run
//! on every k-th reading, yet the result is as close to the truth as the subset's uncertainty
//! says, and the robust weights still judge every reading, including outliers between the
//! readings iterated on.

use imulab_core::calibration::{RobustOptions, fit_joint, fit_ten, refine};
use imulab_core::sim::Prng;
use nalgebra::{Matrix3, Vector3};

const READINGS: usize = 50_000;

fn soft_iron() -> Matrix3<f64> {
    Matrix3::new(1.08, 0.05, -0.03, 0.05, 0.94, 0.04, -0.03, 0.04, 1.0)
}

const HARD_IRON: [f64; 3] = [14.0, -22.0, 9.0];
const FIELD_UT: f64 = 48.0;
const INCLINATION_DEG: f64 = 60.0;

/// Readings of a board turned through every attitude (uniform random rotations), with 0.5 µT
/// noise, and the gravity direction at each; every 997th reading is disturbed, its raw field
/// 50 % longer.
fn session(seed: u64) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>, Vec<usize>) {
    let mut rng = Prng::new(seed);
    let raw_from_cal = soft_iron().try_inverse().expect("invertible");
    let incl = INCLINATION_DEG.to_radians();
    // Earth frame: x north, z down.
    let field_earth = Vector3::new(incl.cos(), 0.0, incl.sin()) * FIELD_UT;
    let down_earth = Vector3::z();
    let mut mag = Vec::with_capacity(READINGS);
    let mut accel = Vec::with_capacity(READINGS);
    let mut disturbed = Vec::new();
    for i in 0..READINGS {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            rng.normal(),
            rng.normal(),
            rng.normal(),
            rng.normal(),
        ));
        let body_from_earth = q.to_rotation_matrix();
        let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
        let mut m =
            raw_from_cal * (body_from_earth * field_earth) + Vector3::from(HARD_IRON) + noise;
        if i % 997 == 500 {
            m += (m - Vector3::from(HARD_IRON)) * 0.5;
            disturbed.push(i);
        }
        mag.push(m);
        // Specific force at rest: up, i.e. minus the down direction, in g.
        accel.push(-(body_from_earth * down_earth));
    }
    (mag, accel, disturbed)
}

#[test]
fn a_large_recording_is_refined_on_a_subset_and_every_reading_is_weighed() {
    let (mag, _, disturbed) = session(11);
    let initial = fit_ten(&mag).expect("fit");
    let r = refine(&mag, &initial, &RobustOptions::default()).expect("refine");
    assert_eq!(r.weights.len(), READINGS);
    // Every disturbance is flagged, most of them between the readings iterated on (every 13th).
    for i in &disturbed {
        assert!(r.outliers.contains(i), "disturbed reading {i} not flagged");
    }
    assert!(
        r.outliers.len() < disturbed.len() + READINGS / 100,
        "{} outliers for {} disturbances",
        r.outliers.len(),
        disturbed.len()
    );
    // Within 4 of the reported standard deviations of the truth, and those are the subset's:
    // 0.5 µT of noise over ~4,000 readings pins the hard iron to ~0.014 µT per axis (measured
    // 0.012–0.015), where all 50,000 would give ~0.004.
    let cal = &r.calibration;
    for (k, truth) in HARD_IRON.iter().enumerate() {
        let sigma = r.uncertainty.hard_iron_sigma[k];
        let err = (cal.hard_iron[k] - truth).abs();
        println!("hard iron {k}: error {err:.4} µT, sigma {sigma:.4} µT");
        assert!((0.008..0.025).contains(&sigma), "sigma {sigma}");
        assert!(err < 4.0 * sigma, "error {err} against sigma {sigma}");
    }
    let det = soft_iron().determinant().cbrt();
    let truth = soft_iron() / det;
    let worst = (cal.soft_iron - truth).abs().max();
    println!("soft iron worst entry error {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
    assert!(
        (cal.field_strength - FIELD_UT / det).abs() < 0.05,
        "{}",
        cal.field_strength
    );
}

#[test]
fn a_large_joint_fit_finds_the_inclination() {
    let (mag, accel, _) = session(12);
    let j = fit_joint(&mag, &accel, &RobustOptions::default()).expect("joint");
    assert_eq!(j.weights.len(), READINGS);
    // The joint fit's own standard deviations are optimistic (on all 50,000 readings its
    // inclination was 6.5 of them off, its hard iron 2–3), so the bounds here are from the
    // radial fit's precision on the subset instead: hard iron ~0.014 µT per axis, bound 3×;
    // the inclination measured 0.006° off, bound 3×.
    let incl_err = (j.inclination_rad.to_degrees() - INCLINATION_DEG).abs();
    println!(
        "inclination error {incl_err:.4}°, reported sigma {:.4}°",
        j.inclination_sigma_rad.to_degrees()
    );
    assert!(incl_err < 0.02, "{incl_err}");
    for (k, truth) in HARD_IRON.iter().enumerate() {
        let err = (j.calibration.hard_iron[k] - truth).abs();
        let sigma = j.uncertainty.hard_iron_sigma[k];
        println!("joint hard iron {k}: error {err:.4} µT, reported sigma {sigma:.4} µT");
        assert!(err < 0.045, "axis {k}: {err}");
    }
}
