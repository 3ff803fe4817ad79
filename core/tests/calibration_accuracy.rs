//! Calibration accuracy against synthetic truth: known hard and soft iron, noise 0.5 %
//! and 2 % of B, coverage full sphere, hemisphere (never upside down) and tilt limited to ±20°
//! and ±30° with any heading, at inclinations 30°, 60° and 67°, with the accelerometer present.
//!
//! Reported per case: hard-iron error (% of B), soft-iron error (largest element difference,
//! soft iron rescaled to `|m_cal| = B`) and the RMS angle between calibrated and true field
//! directions, over the session's readings and over 2,000 directions covering the sphere (the
//! calibration used in any orientation). Asserted: the default fit (`calibrate`, automatic model
//! choice, accelerometer given) at least halves both direction errors of the plain 10-element
//! fit in every limited-tilt case, and matches it on the full sphere and the hemisphere.
//!
//! The table in `core/src/calibration/RESULTS.md` comes from
//! `cargo test -p imulab_core --test calibration_accuracy -- --nocapture`.

use imulab_core::calibration::{CalibrateOptions, MagCalibration, calibrate, fit_ten};
use imulab_core::sim::Prng;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

const FIELD_UT: f64 = 49.0;
const GRAVITY: f64 = 9.806_65;

fn truth_hard() -> Vector3<f64> {
    Vector3::new(12.0, -25.0, 31.0)
}

fn truth_soft() -> Matrix3<f64> {
    Matrix3::new(1.10, 0.06, -0.04, 0.06, 0.92, 0.05, -0.04, 0.05, 1.02)
}

/// How the board was turned during the session.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Coverage {
    /// Uniformly random orientations.
    Sphere,
    /// Any heading, tilt (angle of body z from up) uniform in area up to 90°: never upside down.
    Hemisphere,
    /// Any heading, roll and pitch uniform within ±this many degrees (a board on a desk).
    Tilt(f64),
}

impl Coverage {
    fn label(self) -> String {
        match self {
            Self::Sphere => "full sphere".to_owned(),
            Self::Hemisphere => "hemisphere".to_owned(),
            Self::Tilt(t) => format!("tilt ±{t}°"),
        }
    }
}

/// The readings of one calibration session: magnetometer and accelerometer, paired.
struct CalibrationSession {
    raw: Vec<Vector3<f64>>,
    accel: Vec<Vector3<f64>>,
}

/// A session of `count` readings: NED earth frame, field `FIELD_UT` at `inclination_deg`,
/// magnetometer noise `noise_fraction·B` per axis, accelerometer noise 0.02 m/s² per axis.
fn session(
    coverage: Coverage,
    inclination_deg: f64,
    noise_fraction: f64,
    count: usize,
    seed: u64,
) -> CalibrationSession {
    let mut rng = Prng::new(seed);
    let incl = inclination_deg.to_radians();
    let b_ned = Vector3::new(incl.cos(), 0.0, incl.sin()) * FIELD_UT;
    let soft_inv = truth_soft().try_inverse().expect("invertible truth");
    let mut raw = Vec::with_capacity(count);
    let mut accel = Vec::with_capacity(count);
    for _ in 0..count {
        let earth_from_body = match coverage {
            Coverage::Sphere => {
                let q = nalgebra::Quaternion::new(
                    rng.normal(),
                    rng.normal(),
                    rng.normal(),
                    rng.normal(),
                );
                UnitQuaternion::from_quaternion(q).to_rotation_matrix()
            }
            Coverage::Hemisphere => {
                // Body z (down when flat) within 90° of earth down, any heading and twist.
                let yaw = rng.uniform_in(0.0, std::f64::consts::TAU);
                let azimuth = rng.uniform_in(0.0, std::f64::consts::TAU);
                let tilt = rng.uniform_in(0.0, 1.0).acos(); // uniform in area over the cap
                let axis = Vector3::new(azimuth.cos(), azimuth.sin(), 0.0);
                Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), tilt)
                    * Rotation3::from_euler_angles(0.0, 0.0, yaw)
            }
            Coverage::Tilt(t) => {
                let t = t.to_radians();
                let yaw = rng.uniform_in(0.0, std::f64::consts::TAU);
                let pitch = rng.uniform_in(-t, t);
                let roll = rng.uniform_in(-t, t);
                Rotation3::from_euler_angles(roll, pitch, yaw)
            }
        };
        let body_from_earth = earth_from_body.inverse();
        let field = body_from_earth * b_ned;
        let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        raw.push(soft_inv * field + truth_hard() + noise * (noise_fraction * FIELD_UT));
        let g = body_from_earth * Vector3::new(0.0, 0.0, -GRAVITY);
        accel.push(g + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.02);
    }
    CalibrationSession { raw, accel }
}

struct Errors {
    hard_pct_of_b: f64,
    soft: f64,
    direction_session_deg: f64,
    direction_all_deg: f64,
}

fn errors(cal: &MagCalibration, raw: &[Vector3<f64>]) -> Errors {
    let scaled = cal
        .with_field_strength(FIELD_UT)
        .expect("finite calibration");
    let rms_angle = |pairs: &mut dyn Iterator<Item = (Vector3<f64>, Vector3<f64>)>| {
        let (mut sum, mut n) = (0.0, 0.0);
        for (t, e) in pairs {
            let a = t.angle(&e);
            sum += a * a;
            n += 1.0;
        }
        (sum / n).sqrt().to_degrees()
    };
    let direction_session_deg = rms_angle(
        &mut raw
            .iter()
            .map(|m| (truth_soft() * (m - truth_hard()), scaled.apply(m))),
    );
    let soft_inv = truth_soft().try_inverse().expect("invertible truth");
    let n = 2000;
    let direction_all_deg = rms_angle(&mut (0..n).map(|k| {
        // Fibonacci sphere of true calibrated directions, mapped to raw readings by the truth.
        let z = 1.0 - 2.0 * (f64::from(k) + 0.5) / f64::from(n);
        let r = (1.0 - z * z).sqrt();
        let phi = f64::from(k) * 2.399_963_229_728_653;
        let t = Vector3::new(r * phi.cos(), r * phi.sin(), z) * FIELD_UT;
        (t, scaled.apply(&(soft_inv * t + truth_hard())))
    }));
    Errors {
        hard_pct_of_b: (cal.hard_iron - truth_hard()).norm() / FIELD_UT * 100.0,
        soft: (scaled.soft_iron - truth_soft()).abs().max(),
        direction_session_deg,
        direction_all_deg,
    }
}

fn row(case: &str, fit: &str, e: &Errors) {
    println!(
        "| {case:<34} | {fit:<22} | {:>8.3} | {:>7.4} | {:>7.3} | {:>7.3} |",
        e.hard_pct_of_b, e.soft, e.direction_session_deg, e.direction_all_deg
    );
}

/// RMS of each error over several sessions.
#[derive(Default)]
struct Rms {
    sums: [f64; 4],
    count: f64,
}

impl Rms {
    fn add(&mut self, e: &Errors) {
        for (s, v) in self.sums.iter_mut().zip([
            e.hard_pct_of_b,
            e.soft,
            e.direction_session_deg,
            e.direction_all_deg,
        ]) {
            *s += v * v;
        }
        self.count += 1.0;
    }
    fn get(&self) -> Errors {
        let r = |k: usize| (self.sums[k] / self.count).sqrt();
        Errors {
            hard_pct_of_b: r(0),
            soft: r(1),
            direction_session_deg: r(2),
            direction_all_deg: r(3),
        }
    }
}

/// Sessions per case (errors are RMS over them) and readings per session.
const SESSIONS: u64 = 4;
const READINGS: usize = 500;

#[test]
fn default_fit_with_accelerometer_halves_limited_tilt_errors_and_matches_full_coverage() {
    println!(
        "{SESSIONS} sessions of {READINGS} readings per case, errors RMS over the sessions; accelerometer noise 0.02 m/s²"
    );
    println!(
        "| case | fit | hard-iron error, % of B | soft-iron max abs error | direction RMS °, session | direction RMS °, all orientations |"
    );
    println!("|---|---|---:|---:|---:|---:|");
    let mut failures = Vec::new();
    let mut seed = 1000;
    for noise in [0.005, 0.02] {
        for coverage in [
            Coverage::Sphere,
            Coverage::Hemisphere,
            Coverage::Tilt(20.0),
            Coverage::Tilt(30.0),
        ] {
            for incl in [30.0, 60.0, 67.0] {
                let case = format!(
                    "{}, incl {incl}°, noise {} %",
                    coverage.label(),
                    noise * 100.0
                );
                let (mut ten_rms, mut auto_rms) = (Rms::default(), Rms::default());
                let mut models = Vec::new();
                for _ in 0..SESSIONS {
                    seed += 1;
                    let s = session(coverage, incl, noise, READINGS, seed);
                    let ten = fit_ten(&s.raw).expect("10-element fit");
                    let auto = calibrate(&s.raw, Some(&s.accel), &CalibrateOptions::default())
                        .expect("default fit");
                    ten_rms.add(&errors(&ten, &s.raw));
                    auto_rms.add(&errors(&auto.calibration, &s.raw));
                    models.push(auto.calibration.model.as_str());
                }
                models.dedup();
                let (et, ea) = (ten_rms.get(), auto_rms.get());
                row(&case, "10-element", &et);
                row(&case, &format!("default ({})", models.join("/")), &ea);
                let ok = match coverage {
                    Coverage::Tilt(_) => {
                        ea.direction_session_deg <= 0.5 * et.direction_session_deg
                            && ea.direction_all_deg <= 0.5 * et.direction_all_deg
                    }
                    // "Matches": no worse than 10 % (plus 0.005°) above the 10-element fit.
                    Coverage::Sphere | Coverage::Hemisphere => {
                        ea.direction_session_deg <= 1.1 * et.direction_session_deg + 0.005
                            && ea.direction_all_deg <= 1.1 * et.direction_all_deg + 0.005
                    }
                };
                if !ok {
                    failures.push(format!(
                        "{case}: default {:.3}°/{:.3}° vs 10-element {:.3}°/{:.3}°",
                        ea.direction_session_deg,
                        ea.direction_all_deg,
                        et.direction_session_deg,
                        et.direction_all_deg
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
