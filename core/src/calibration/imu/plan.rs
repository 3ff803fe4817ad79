//! The guided session's pose plan: the attitudes the user is asked to hold, in order, and how
//! long. The app walks the user through it; the simulator's planned session
//! ([`crate::sim::GuidedSession::planned`]) follows it as a hand would.
//!
//! **Why these attitudes.** Each face up in turn, then the diagonals between them. Gravity
//! along ±x, ±y, ±z observes each accelerometer axis's bias apart from its scale (a bias
//! shifts the two opposite readings the same way, a scale error opposite ways); the diagonals
//! add the pairs of axes the non-orthogonality angles couple. Reached by the smallest turn,
//! consecutive faces are a quarter turn apart about a horizontal axis, and the six faces go
//! about every body axis, each degree of it with gravity off that axis (a turn about the
//! vertical is not seen by the accelerometer and calibrates no gyro scale): over one pass
//! without a hand's errors ([`ideal_pass`]) the x, y and z axes turn 282°, 334° and 430° as the
//! fit counts a turn ([`super::observed_turns`]: as far as it carries gravity about the axis).
//! On the simulator's planned session ([`crate::sim::GuidedSession::planned`], a hand's misses
//! and yaw added) the fit's `turned_rad` is 235°–534° per axis on PRNG seeds 1–16 (233°–599° on
//! 101–124), above the 180° each axis needs. The poses' scatter (the mean of `u·uᵀ` over the
//! twelve up directions `u`, trace 1) is isotropic: its eigenvalues are all 1/3, the most its
//! smallest can be, where a random set of poses leaves the smallest well below it.
//!
//! **Why the hold.** A first rest of 3 s, then eleven turns of 2.5 s each followed by a hold
//! of [`HOLD_SECS`]: a session of two minutes (118.5 s). The hold was chosen on the simulator's
//! planned session (MPU-6050 grade, PRNG seeds 1–16) among two-minute sessions of 12 poses
//! held 7.8 s, 16 of 5 s, 20 of 3.5 s and 24 of 2.5 s (the plan repeated), and 12 of 3 s
//! (63.5 s). The largest accelerometer and gyro scale errors on those seeds: 0.026 % and
//! 0.030 % (12 poses), 0.025 % and 0.029 % (16), 0.034 % and 0.030 % (20), 0.032 % and
//! 0.035 % (24), 0.044 % and 0.061 % (12 of 3 s). Twelve poses tie with sixteen and need no
//! repeated targets (the app takes each target once), so twelve, the hold rounded to 8 s
//! (0.033 % and 0.037 % on seeds 1–16).
//!
//! These figures, the turns included, come from
//! `cargo run --release -p imulab_core --example imu_cal_plan` (`core/examples/imu_cal_plan.rs`;
//! `-- --seeds 101-124` for the seeds the tests hold out, `--per-seed` for each session); the
//! scatter's eigenvalues and the one pass's turns are also printed by this module's test
//! `cargo test -p imulab_core --lib calibration::imu::plan -- --nocapture`.

use nalgebra::{UnitQuaternion, Vector3};

use super::StillInterval;
use crate::formats::ImuSample;

/// Poses in the plan, the first rest included (core needs
/// [`super::ImuCalibOptions::min_poses`]; more make the fit surer).
pub const POSES: usize = 12;

/// How long each pose is asked to be held, s (core uses any still interval of at least
/// [`super::ImuCalibOptions::min_still_secs`]; a longer hold averages the still means' noise
/// down). With the plan's eleven turns and a first rest of 3 s, a session of two minutes.
pub const HOLD_SECS: f64 = 8.0;

/// The attitudes asked for, as the body axis that points up (not normalised).
pub const TARGETS_UP: [[f64; 3]; POSES] = [
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, -1.0],
    [-1.0, 0.0, 0.0],
    [0.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
    [-1.0, 0.0, 1.0],
    [0.0, -1.0, 1.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
];

/// The body axis that points up in target attitude `i` (unit; the plan repeats past
/// [`POSES`]).
#[must_use]
pub fn target_up(i: usize) -> Vector3<f64> {
    let [x, y, z] = TARGETS_UP[i % POSES];
    Vector3::new(x, y, z).normalize()
}

/// The attitude (`earth_from_body`, NED) that points target `i`'s axis up, reached from
/// `earth_from_body` by the smallest turn.
#[must_use]
pub fn target_attitude(i: usize, earth_from_body: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let up_earth = -Vector3::z();
    let axis_now = earth_from_body * target_up(i);
    // Opposite directions: half a turn about north.
    let turn = UnitQuaternion::rotation_between(&axis_now, &up_earth).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    turn * earth_from_body
}

/// One pass of the plan as an ideal session at 100 Hz: error-free gyro and accelerometer
/// readings, a second still in each target attitude, each reached from the last by its
/// smallest turn over 2.5 s (the rate a raised cosine), and the still intervals by
/// construction: what the turn figures in these docs are counted on.
#[must_use]
pub fn ideal_pass() -> (Vec<ImuSample>, Vec<StillInterval>) {
    let rate_hz = 100.0;
    let (hold, turn) = (100usize, 250usize);
    let mut q = target_attitude(0, &UnitQuaternion::identity());
    let (mut samples, mut intervals) = (Vec::new(), Vec::new());
    let push = |samples: &mut Vec<ImuSample>, q: &UnitQuaternion<f64>, w: Vector3<f64>| {
        let up_body = q.inverse_transform_vector(&-Vector3::z());
        samples.push(ImuSample {
            time_secs: samples.len() as f64 / rate_hz,
            gyro_rad_per_s: Some(w),
            accel_m_per_s2: Some(up_body * crate::STANDARD_GRAVITY_M_PER_S2),
            mag_ut: None,
        });
    };
    for i in 0..POSES {
        if i > 0 {
            let next = target_attitude(i, &q);
            let phi = (q.inverse() * next).scaled_axis();
            for k in 0..turn {
                let s = (k as f64 + 0.5) / turn as f64;
                let w = phi * rate_hz / turn as f64 * (1.0 - (std::f64::consts::TAU * s).cos());
                q *= UnitQuaternion::from_scaled_axis(w / rate_hz);
                push(&mut samples, &q, w);
            }
            q = next;
        }
        let start = samples.len();
        for _ in 0..hold {
            push(&mut samples, &q, Vector3::zeros());
        }
        intervals.push(StillInterval {
            recording: 0,
            start,
            end: samples.len(),
        });
    }
    (samples, intervals)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn target_attitudes_point_their_axis_up() {
        let now = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        for i in 0..POSES {
            let q = target_attitude(i, &now);
            let up = q * target_up(i);
            assert!((up - (-Vector3::z())).norm() < 1e-9, "target {i}: {up:?}");
        }
    }

    #[test]
    fn the_plans_poses_scatter_gravity_evenly_and_turn_every_axis() {
        let scatter = (0..POSES)
            .map(|i| target_up(i) * target_up(i).transpose())
            .sum::<Matrix3<f64>>()
            / POSES as f64;
        let mut eig: Vec<f64> = scatter.symmetric_eigenvalues().iter().copied().collect();
        eig.sort_by(f64::total_cmp);
        println!("scatter eigenvalues {eig:?}");
        assert!(eig[0] > 0.3, "{eig:?}");
        // One pass by the smallest turns from the first target, about each body axis, as the
        // fit counts it.
        let (samples, intervals) = ideal_pass();
        let turned = super::super::observed_turns(&samples, &intervals).between_still_rad;
        println!("turned {:?}°", turned.map(f64::to_degrees));
        assert!(turned.min() > 270f64.to_radians(), "{turned:?}");
    }
}
