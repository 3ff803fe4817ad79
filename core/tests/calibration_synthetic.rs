//! Calibration accuracy on synthetic data with known hard and soft iron: full-sphere clouds from
//! the project's simulator, and limited-tilt sessions (any heading, tilt within ±20° or ±30°) at
//! several inclinations, at magnetometer noise 0.5 % and 2 % of B. Prints the table that
//! `core/src/calibration/RESULTS.md` records.

use imulab_core::calibration::{
    CalibrateOptions, MagCalibration, RobustOptions, calibrate, fit_ellipsoid, fit_four, fit_joint,
    fit_seven, fit_ten, refine,
};
use imulab_core::sim::{Prng, SimConfig, simulate};
use nalgebra::{Matrix3, Rotation3, Vector3};

const FIELD_UT: f64 = 49.0;

fn truth_hard() -> Vector3<f64> {
    Vector3::new(12.0, -25.0, 31.0)
}

fn truth_soft() -> Matrix3<f64> {
    Matrix3::new(1.10, 0.06, -0.04, 0.06, 0.92, 0.05, -0.04, 0.05, 1.02)
}

/// The readings of one calibration session: magnetometer and accelerometer, paired.
struct CalibrationSession {
    raw: Vec<Vector3<f64>>,
    accel: Vec<Vector3<f64>>,
}

/// Full-sphere tumbling from the simulator.
fn simulated_sphere(noise_fraction: f64, seed: u64) -> CalibrationSession {
    let cfg = SimConfig {
        duration_secs: 120.0,
        rate_hz: 50.0,
        seed,
        hard_iron_ut: truth_hard(),
        soft_iron: truth_soft(),
        field_strength_ut: FIELD_UT,
        mag_noise_ut: noise_fraction * FIELD_UT,
        ..SimConfig::default()
    };
    let out = simulate(&cfg).expect("simulator config is valid");
    let mut raw = Vec::new();
    let mut accel = Vec::new();
    for s in &out.samples {
        if let (Some(m), Some(a)) = (s.mag_ut, s.accel_m_per_s2) {
            raw.push(m);
            accel.push(a);
        }
    }
    CalibrationSession { raw, accel }
}

/// Any heading, roll and pitch uniform within ±`tilt_deg` (board on a desk), NED earth frame.
fn limited_tilt(
    tilt_deg: f64,
    inclination_deg: f64,
    noise_fraction: f64,
    seed: u64,
    count: usize,
) -> CalibrationSession {
    let mut rng = Prng::new(seed);
    let incl = inclination_deg.to_radians();
    let b_ned = Vector3::new(incl.cos(), 0.0, incl.sin()) * FIELD_UT;
    let soft_inv = truth_soft().try_inverse().expect("invertible truth");
    let tilt = tilt_deg.to_radians();
    let mut raw = Vec::new();
    let mut accel = Vec::new();
    for _ in 0..count {
        let yaw = rng.uniform_in(0.0, std::f64::consts::TAU);
        let pitch = rng.uniform_in(-tilt, tilt);
        let roll = rng.uniform_in(-tilt, tilt);
        let earth_from_body = Rotation3::from_euler_angles(roll, pitch, yaw);
        let body_from_earth = earth_from_body.inverse();
        let field = body_from_earth * b_ned;
        let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        raw.push(soft_inv * field + truth_hard() + noise * (noise_fraction * FIELD_UT));
        let g = body_from_earth * Vector3::new(0.0, 0.0, -9.806_65);
        let an = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.02;
        accel.push(g + an);
    }
    CalibrationSession { raw, accel }
}

struct Errors {
    hard_pct_of_b: f64,
    soft: f64,
    direction_rms_deg: f64,
    /// Over field directions spread uniformly over the sphere (every orientation).
    direction_all_rms_deg: f64,
}

/// Errors of a calibration against the truth, the direction error evaluated on the readings.
fn errors(cal: &MagCalibration, raw: &[Vector3<f64>]) -> Errors {
    let scaled = cal
        .with_field_strength(FIELD_UT)
        .expect("finite calibration");
    let hard_pct_of_b = (cal.hard_iron - truth_hard()).norm() / FIELD_UT * 100.0;
    let soft = (scaled.soft_iron - truth_soft()).abs().max();
    let mut sum = 0.0;
    for m in raw {
        let t = truth_soft() * (m - truth_hard());
        let e = scaled.apply(m);
        let ang = t.angle(&e);
        sum += ang * ang;
    }
    let direction_rms_deg = (sum / raw.len() as f64).sqrt().to_degrees();
    // Fibonacci sphere of true body-field directions, mapped to raw readings by the truth.
    let soft_inv = truth_soft().try_inverse().expect("invertible truth");
    let n = 2000;
    let mut sum = 0.0;
    for k in 0..n {
        let z = 1.0 - 2.0 * (f64::from(k) + 0.5) / f64::from(n);
        let r = (1.0 - z * z).sqrt();
        let phi = f64::from(k) * 2.399_963_229_728_653;
        let t = Vector3::new(r * phi.cos(), r * phi.sin(), z) * FIELD_UT;
        let m = soft_inv * t + truth_hard();
        let ang = t.angle(&scaled.apply(&m));
        sum += ang * ang;
    }
    Errors {
        hard_pct_of_b,
        soft,
        direction_rms_deg,
        direction_all_rms_deg: (sum / f64::from(n)).sqrt().to_degrees(),
    }
}

fn row(label: &str, e: &Errors) {
    println!(
        "| {label:<44} | {:>8.3} | {:>7.4} | {:>8.3} | {:>8.3} |",
        e.hard_pct_of_b, e.soft, e.direction_rms_deg, e.direction_all_rms_deg
    );
}

#[test]
fn full_sphere_recovers_truth() {
    println!(
        "| case | hard-iron error % of B | soft-iron max abs error | direction RMS ° (session) | direction RMS ° (all orientations) |"
    );
    for (noise, hard_max, soft_max, dir_max) in [(0.005, 0.3, 0.004, 0.2), (0.02, 1.0, 0.015, 0.6)]
    {
        let s = simulated_sphere(noise, 7);
        assert!(s.raw.len() > 5000);
        let ten = fit_ten(&s.raw).expect("10-element");
        let ell = fit_ellipsoid(&s.raw).expect("ellipsoid");
        let refined = refine(&s.raw, &ten, &RobustOptions::default()).expect("refine");
        let auto = calibrate(&s.raw, None, &CalibrateOptions::default()).expect("auto");
        let auto_acc =
            calibrate(&s.raw, Some(&s.accel), &CalibrateOptions::default()).expect("auto");
        let joint = fit_joint(&s.raw, &s.accel, &RobustOptions::default()).expect("joint");
        let pct = noise * 100.0;
        for (name, cal) in [
            ("10-element", &ten),
            ("ellipsoid", &ell),
            ("10-element + robust refine", &refined.calibration),
            ("auto (mag only)", &auto.calibration),
            ("auto (mag + accel)", &auto_acc.calibration),
            ("joint", &joint.calibration),
        ] {
            let e = errors(cal, &s.raw);
            row(&format!("sphere, noise {pct} % of B: {name}"), &e);
            assert!(
                e.hard_pct_of_b < hard_max,
                "{name} {pct}%: hard {}",
                e.hard_pct_of_b
            );
            assert!(e.soft < soft_max, "{name} {pct}%: soft {}", e.soft);
            assert!(
                e.direction_rms_deg < dir_max,
                "{name} {pct}%: dir {}",
                e.direction_rms_deg
            );
        }
        // Field strength and its uncertainty.
        let rb = refined
            .calibration
            .with_field_strength(FIELD_UT)
            .expect("scale");
        assert!((refined.calibration.raw_field_strength - FIELD_UT).abs() / FIELD_UT < 0.01);
        let sig = refined.uncertainty.hard_iron_sigma;
        println!(
            "  refined hard-iron sigma {sig:?} µT, B sigma {:.4} µT",
            refined.uncertainty.field_strength_sigma
        );
        assert!(
            sig.iter()
                .all(|s| *s > 0.0 && *s < 0.2 * noise * FIELD_UT + 0.05)
        );
        assert!(rb.fit_error_percent.is_finite());
        // Coverage of a full tumbling session passes MotionCal's gaps test.
        assert!(
            auto.coverage.gaps_percent < 15.0,
            "gaps {}",
            auto.coverage.gaps_percent
        );
        assert!(auto.coverage.wobble_percent < 4.0);
        let incl = auto_acc.inclination.expect("accel given");
        assert!(
            (incl.mean_rad.to_degrees() - 67.0).abs() < 0.5,
            "incl {}",
            incl.mean_rad.to_degrees()
        );
        assert!((joint.inclination_rad.to_degrees() - 67.0).abs() < 0.3);
        assert_eq!(
            auto.field_check,
            Some(imulab_core::calibration::FieldCheck::Plausible)
        );
        // NXP 4- and 7-element fits see the soft iron as error, but the hard iron stays close.
        for f in [fit_four, fit_seven] {
            let c = f(&s.raw).expect("fit");
            assert!((c.hard_iron - truth_hard()).norm() / FIELD_UT < 0.05);
        }
    }
}

#[test]
fn limited_tilt_joint_fit_halves_direction_error() {
    println!(
        "| case | hard-iron error % of B | soft-iron max abs error | direction RMS ° (session) | direction RMS ° (all orientations) |"
    );
    let mut seed = 100;
    let mut failures = Vec::new();
    for noise in [0.005, 0.02] {
        for tilt in [20.0, 30.0] {
            for incl in [30.0, 60.0, 67.0] {
                for count in [300, 3000] {
                    seed += 1;
                    let s = limited_tilt(tilt, incl, noise, seed, count);
                    let pct = noise * 100.0;
                    let label = format!("tilt ±{tilt}°, incl {incl}°, noise {pct} %, n {count}");
                    let ten = fit_ten(&s.raw);
                    let joint =
                        fit_joint(&s.raw, &s.accel, &RobustOptions::default()).expect("joint");
                    let auto = calibrate(&s.raw, Some(&s.accel), &CalibrateOptions::default())
                        .expect("auto with accel");
                    let ej = errors(&joint.calibration, &s.raw);
                    let ea = errors(&auto.calibration, &s.raw);
                    row(&format!("{label}: joint"), &ej);
                    row(&format!("{label}: auto (mag + accel)"), &ea);
                    if auto.calibration.model != imulab_core::calibration::FitModel::Joint {
                        failures.push(format!("{label}: auto chose {}", auto.reason));
                    }
                    match ten {
                        Ok(ten) => {
                            let et = errors(&ten, &s.raw);
                            row(&format!("{label}: 10-element"), &et);
                            // Where the 10-element fit fails (the "disc" session: > 0.5° RMS), the
                            // default fit with the accelerometer must at least halve its error;
                            // where it already works it must not do worse over all orientations.
                            let ok = if et.direction_rms_deg > 0.5 {
                                ea.direction_rms_deg <= 0.5 * et.direction_rms_deg
                                    && ea.direction_all_rms_deg <= 0.5 * et.direction_all_rms_deg
                            } else {
                                ea.direction_all_rms_deg <= et.direction_all_rms_deg
                                    && ea.direction_rms_deg <= et.direction_rms_deg + 0.25
                            };
                            if !ok {
                                failures.push(format!(
                                    "{label}: auto {} / {} vs 10-element {} / {}",
                                    ea.direction_rms_deg,
                                    ea.direction_all_rms_deg,
                                    et.direction_rms_deg,
                                    et.direction_all_rms_deg
                                ));
                            }
                        }
                        Err(e) => println!("| {label}: 10-element | failed: {e} |"),
                    }
                    if (joint.inclination_rad.to_degrees() - incl).abs() > 1.0 {
                        failures.push(format!(
                            "{label}: inclination {}",
                            joint.inclination_rad.to_degrees()
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
