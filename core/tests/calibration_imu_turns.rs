//! What the turns of a guided session observe of each gyro axis's scale
//! (`calibration::imu::observed_turns`) and the guided fit's refusal of an axis turned too
//! little, on sessions built turn by turn with known turns and gyro errors
//! (`imu_turn_sessions`): a turn counts as far as it carries gravity about the axis, only from
//! one still attitude to the next, with the gyro's bias taken out; the fit refuses exactly
//! the axes that measure leaves short, with its figures; and an axis turned enough whose turns
//! leave it undetermined (one turn about it, or a second that repeats the first's pair of
//! attitudes) is refused with what to do, which then determines it.

use imulab_core::calibration::imu::{
    ImuCalibError, ImuCalibOptions, ObservedTurns, calibrate_imu, observed_turns, plan,
    still_intervals,
};
use imulab_core::formats::ImuSample;
use imulab_core::sim::{GuidedSession, SimConfig, grades};
use nalgebra::Vector3;

#[path = "imu_turn_sessions/mod.rs"]
mod sessions;

use sessions::{GyroErrors, Step};

/// `observed_turns` over the still intervals the fit uses, degrees.
fn turns_deg(samples: &[ImuSample]) -> (Vector3<f64>, Vector3<f64>) {
    let intervals = still_intervals(samples, &ImuCalibOptions::default()).expect("still");
    let ObservedTurns {
        between_still_rad,
        since_last_still_rad,
    } = observed_turns(samples, &intervals);
    (
        between_still_rad.map(f64::to_degrees),
        since_last_still_rad.map(f64::to_degrees),
    )
}

/// Flat (z up), tipped 90° onto its side about x: z is level.
fn z_level() -> Vec<Step> {
    vec![Step::Turn(Vector3::x(), 90.0, 2.0), Step::Hold(3.0)]
}

#[test]
fn a_turn_counts_as_far_as_it_carries_gravity_about_the_axis_between_two_still_attitudes() {
    let g = GyroErrors::consumer();
    let z = Vector3::z();
    // The truth: the gyro reads its scale times the turn, so 200° about a level z reads 206°.
    let read = 200.0 * g.scale.z;

    // One turn about a level z, held after: counted, about z alone.
    let mut steps = z_level();
    steps.extend([Step::Turn(z, 200.0, 3.0), Step::Hold(3.0)]);
    let (between, since) = turns_deg(&sessions::session(&steps, &g));
    println!("200° about a level z: between {between:.1?}, since {since:.1?}");
    assert!((between.x - 90.0 * g.scale.x).abs() < 2.0, "{between:?}");
    assert!((between.z - read).abs() < 2.0, "{between:?}");
    assert!(
        between.y < 2.0 && since.amax() < 1.0,
        "{between:?} {since:?}"
    );

    // The same turn with the board not yet held still after it: it is the turn going on, not
    // one between two still attitudes.
    let mut moving = z_level();
    moving.extend([Step::Turn(z, 200.0, 3.0), Step::Hold(0.6)]);
    let (between, since) = turns_deg(&sessions::session(&moving, &g));
    println!("200° about a level z, not held: between {between:.1?}, since {since:.1?}");
    assert!(between.z < 2.0, "{between:?}");
    assert!((since.z - read).abs() < 2.0, "{since:?}");

    // Spun flat on the table, about the vertical: gravity stays where it was.
    let spin = [Step::Turn(z, 360.0, 3.0), Step::Hold(3.0)];
    let (between, _) = turns_deg(&sessions::session(&spin, &g));
    println!("360° flat: between {between:.1?}");
    assert!(between.amax() < 2.0, "{between:?}");

    // There and back about a level z, six times 45° in one move: gravity ends where it began.
    let mut wiggle = z_level();
    for _ in 0..3 {
        wiggle.extend([Step::Turn(z, 45.0, 0.8), Step::Turn(z, -45.0, 0.8)]);
    }
    wiggle.push(Step::Hold(3.0));
    let (between, _) = turns_deg(&sessions::session(&wiggle, &g));
    println!("6 × 45° back and forth about a level z: between {between:.1?}");
    assert!(between.z < 2.0, "{between:?}");

    // A bias that drifts (1 °/s over a minute) is taken out between the still means on either
    // side: a session never turned about z still counts next to nothing about it.
    let drifting = GyroErrors {
        drift_rad_per_s2: Vector3::repeat(1f64.to_radians() / 60.0),
        ..g
    };
    let (between, _) = turns_deg(&sessions::session(
        &sessions::plan_by_x_and_y_turns(4.0),
        &drifting,
    ));
    println!("the plan by x and y turns, a drifting bias: between {between:.1?}");
    assert!(between.z < 3.0 && between.imin() == 2, "{between:?}");
}

/// The fit on `steps`, with what `observed_turns` counts.
fn fit(steps: &[Step], g: &GyroErrors) -> (Result<f64, ImuCalibError>, Vector3<f64>) {
    let samples = sessions::session(steps, g);
    let (between, _) = turns_deg(&samples);
    let cal = calibrate_imu(&samples, &ImuCalibOptions::default());
    if let Ok(c) = &cal {
        assert_eq!(c.turned_rad.map(f64::to_degrees), between);
    }
    // The z scale's error against the truth (the gyro reads `scale`, the fit divides by it).
    (
        cal.map(|c| c.gyro_matrix[(2, 2)] * g.scale.z - 1.0),
        between,
    )
}

/// The refusal of an axis, with its figures equal to `observed_turns`'.
fn assert_refused(result: &Result<f64, ImuCalibError>, between: &Vector3<f64>, context: &str) {
    match result {
        Err(ImuCalibError::Unobserved {
            axis, turned_deg, ..
        }) => {
            assert_eq!(*axis, "z", "{context}");
            // The same function on the same intervals: the very same number.
            assert_eq!(turned_deg.to_bits(), between.z.to_bits(), "{context}");
        }
        other => panic!("{context}: {other:?} (turned {between:?}°)"),
    }
}

#[test]
fn the_fit_refuses_an_axis_on_the_turns_that_observe_it_and_on_no_others() {
    let g = GyroErrors::consumer();
    let z = Vector3::z();
    let plan = sessions::plan_by_x_and_y_turns(4.0);

    // Every attitude of the plan, reached without a turn about z.
    let (result, between) = fit(&plan, &g);
    println!("plan by x and y turns: {result:?}, turned {between:.0?}°");
    assert_refused(&result, &between, "no turn about z");

    // A flat spin about z (the board lying on z) turns z a full turn and shows gravity
    // nothing: the z scale is no better known, and the fit says so rather than return one.
    let mut spun = vec![Step::Turn(z, 360.0, 3.0), Step::Hold(4.0)];
    spun.extend(plan.iter().copied());
    let (result, between) = fit(&spun, &g);
    println!("plus a flat spin: {result:?}, turned {between:.0?}°");
    assert_refused(&result, &between, "a flat spin about z");

    // Back and forth about a level z in one move: no net turn for the gravity to show.
    let mut wiggled = plan.clone();
    for _ in 0..3 {
        wiggled.extend([Step::Turn(z, 45.0, 0.8), Step::Turn(z, -45.0, 0.8)]);
    }
    wiggled.push(Step::Hold(4.0));
    let (result, between) = fit(&wiggled, &g);
    println!("plus 6 × 45° back and forth about z: {result:?}, turned {between:.0?}°");
    assert_refused(&result, &between, "back and forth about z");

    // Turned about a level z in several attitudes: fitted, its z scale near the truth.
    let mut turned = plan.clone();
    for axis in [Vector3::x(), Vector3::y()] {
        turned.extend([Step::Turn(axis, 90.0, 2.0), Step::Hold(4.0)]);
        turned.extend([Step::Turn(z, 120.0, 2.0), Step::Hold(4.0)]);
        turned.extend([Step::Turn(z, -60.0, 2.0), Step::Hold(4.0)]);
    }
    let (result, between) = fit(&turned, &g);
    println!("plus turns about a level z: {result:?}, turned {between:.0?}°");
    let z_scale_error = result.expect("fitted");
    assert!(between.z > 180.0, "{between:?}");
    assert!(z_scale_error.abs() < 2e-3, "z scale error {z_scale_error}");
}

#[test]
fn the_planned_sessions_turns_are_what_the_fit_reports_and_every_axis_has_enough() {
    let options = ImuCalibOptions::default();
    for seed in [1, 2, 3] {
        let session = GuidedSession::planned();
        let config = grades::grade("mpu6050")
            .expect("grade")
            .apply(session.config(SimConfig {
                seed,
                ..SimConfig::default()
            }));
        let out = session.simulate(&config).expect("sim");
        let (between, _) = turns_deg(&out.samples);
        let cal = calibrate_imu(&out.samples, &options).expect("fitted");
        println!("planned session, seed {seed}: turned {between:.0?}°");
        assert_eq!(cal.turned_rad.map(f64::to_degrees), between);
        assert!(between.min() > 1.4 * options.min_turn_rad.to_degrees());
    }
    // The plan without a hand's errors: every axis turned well past what it needs.
    let (samples, intervals) = plan::ideal_pass();
    let ideal = observed_turns(&samples, &intervals).between_still_rad;
    assert!(ideal.min() > 1.5 * options.min_turn_rad, "{ideal:?}");
}

#[test]
fn an_axis_turned_enough_but_not_determined_is_refused_with_what_to_do_which_determines_it() {
    let g = GyroErrors::consumer();
    let options = ImuCalibOptions::default();
    let z = Vector3::z();
    let hold = Step::Hold(4.0);
    // Every attitude of the plan by x and y turns, then turns about a level z.
    let with = |turns: &[f64]| {
        let mut steps = sessions::plan_by_x_and_y_turns(4.0);
        for &deg in turns {
            steps.extend([Step::Turn(z, deg, 3.0), hold]);
        }
        steps
    };
    // One turn carries one gravity direction into another, and so does a whole family of
    // turns about other axes: 206° counted, past the 180° needed, and z's scale and direction
    // are left free. So is a turn back the way it came, and a half turn after a half turn
    // (between the same two opposite sides).
    for (turns, what) in [
        (&[200.0][..], "one turn of 200°"),
        (&[200.0, -200.0][..], "200° and back"),
        (&[180.0, 180.0][..], "two half turns"),
    ] {
        let samples = sessions::session(&with(turns), &g);
        let (between, _) = turns_deg(&samples);
        let result = calibrate_imu(&samples, &options);
        println!("{what}: turned {between:.0?}°: {result:?}");
        assert!(
            between.z > options.min_turn_rad.to_degrees(),
            "{what}: {between:?}"
        );
        match result {
            Err(ImuCalibError::GyroAxisUndetermined {
                axis,
                scale_sigma_pct,
                axis_sigma_deg,
                max_sigma_pct,
            }) => {
                assert_eq!(axis, "z", "{what}");
                assert!((max_sigma_pct - options.max_sigma * 100.0).abs() < 1e-12);
                // Far above the bound, not at its edge: 16–25 % and 18–30° measured.
                assert!(
                    scale_sigma_pct > 10.0 * max_sigma_pct,
                    "{what}: {scale_sigma_pct}"
                );
                assert!(axis_sigma_deg > 10.0, "{what}: {axis_sigma_deg}");
            }
            other => panic!("{what}: {other:?}"),
        }
    }
    // The refusal says what to do, and doing it determines z: a quarter turn on from where the
    // board is, either way.
    let refusal = calibrate_imu(&sessions::session(&with(&[200.0]), &g), &options)
        .expect_err("refused")
        .to_string();
    assert!(
        refusal.contains("turn the board about z again from another attitude, a quarter turn"),
        "{refusal}"
    );
    for turns in [[200.0, 90.0], [200.0, -90.0]] {
        let samples = sessions::session(&with(&turns), &g);
        let cal = calibrate_imu(&samples, &options).expect("fitted");
        let z_scale_error = cal.gyro_matrix[(2, 2)] * g.scale.z - 1.0;
        println!(
            "200° then {}°: z scale error {:.4} %, z σ {:.4} %",
            turns[1],
            z_scale_error * 100.0,
            cal.gyro_axis_sigma().z * 100.0
        );
        // Measured: errors 0.001 % and 0.009 %, σ 0.064 % and 0.057 %.
        assert!(z_scale_error.abs() < 1e-3, "{turns:?}: {z_scale_error}");
        assert!(
            cal.gyro_axis_sigma().z < options.max_sigma / 10.0,
            "{turns:?}"
        );
    }
}
