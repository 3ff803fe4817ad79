//! The conventions stated in the crate docs, checked on concrete numbers.

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::filter::initial_earth_from_body;
use imulab_core::rotation::{
    matrix_from_quat, quat_from_matrix, quat_from_wxyz, quat_from_ypr, quat_to_wxyz, ypr_from_quat,
};
use imulab_core::sim::{SimConfig, simulate};
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::{FRAC_PI_2, PI};

fn close(a: Vector3<f64>, b: Vector3<f64>) -> bool {
    (a - b).norm() < 1e-12
}

#[test]
fn earth_from_body_maps_body_coordinates_to_earth_coordinates() {
    // Yaw +90° in NED: the body's x axis (nose) points east.
    let earth_from_body = quat_from_ypr(FRAC_PI_2, 0.0, 0.0);
    assert!(close(
        earth_from_body * Vector3::x(),
        Vector3::new(0.0, 1.0, 0.0)
    ));
    // Its inverse takes earth coordinates to body coordinates: north is on the body's −y side.
    assert!(close(
        earth_from_body.inverse() * Vector3::x(),
        Vector3::new(0.0, -1.0, 0.0)
    ));
    // Pitch +30°: nose up, so the body x axis has a negative (upward) NED z component.
    let nose = quat_from_ypr(0.0, 30f64.to_radians(), 0.0) * Vector3::x();
    assert!(close(
        nose,
        Vector3::new(30f64.to_radians().cos(), 0.0, -0.5)
    ));
    // Roll +90°: right wing (body y) down.
    let wing = quat_from_ypr(0.0, 0.0, FRAC_PI_2) * Vector3::y();
    assert!(close(wing, Vector3::z()));
    // The matrix maps the same way as the quaternion.
    let q = quat_from_ypr(0.3, -1.1, 2.0);
    let m = matrix_from_quat(&q);
    let v = Vector3::new(0.2, -0.7, 1.5);
    let mv = Vector3::new(
        m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
        m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
        m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z,
    );
    assert!(close(mv, q * v));
    let na = q.to_rotation_matrix();
    for (r, row) in m.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            assert!((x - na[(r, c)]).abs() < 1e-15);
        }
    }
}

#[test]
fn composition_order_q2_after_q1() {
    // q = q2 ⊗ q1 applies q1 first (NXP's Sensor Fusion Library user guide, section 10.2
    // (quaternions), point 5).
    let q1 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
    let q2 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2);
    let v = Vector3::x();
    assert!(close((q2 * q1) * v, q2 * (q1 * v)));
    assert!(close((q2 * q1) * v, Vector3::z()));
}

#[test]
fn wxyz_order_round_trips_across_nalgebra_storage() {
    let wxyz = [0.5, 0.5, -0.5, 0.5];
    let q = quat_from_wxyz(wxyz);
    // nalgebra stores [x, y, z, w]: the trap the helpers exist for.
    assert_eq!(q.coords.as_slice(), &[0.5, -0.5, 0.5, 0.5]);
    assert_eq!(quat_to_wxyz(&q).map(f64::to_bits), wxyz.map(f64::to_bits));
    assert_eq!((q.w, q.i, q.j, q.k), (0.5, 0.5, -0.5, 0.5));
    // A 90° rotation about z, scalar first: [cos 45°, 0, 0, sin 45°].
    let expected = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
    let h = 0.5f64.sqrt();
    let qz = quat_from_wxyz([h, 0.0, 0.0, h]);
    assert!(qz.angle_to(&expected) < 1e-15);
    // Not normalised in: normalised out.
    let q = quat_from_wxyz([2.0, 0.0, 0.0, 0.0]);
    assert_eq!(
        quat_to_wxyz(&q).map(f64::to_bits),
        [1.0, 0.0, 0.0, 0.0].map(f64::to_bits)
    );
}

#[test]
fn ned_gravity_and_specific_force() {
    let config = SimConfig::ideal();
    // Gravity points down = +z in NED; the accelerometer reads the opposite (specific force up).
    assert_eq!(
        config.specific_force_ned_m_per_s2(),
        Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_M_PER_S2)
    );
    // Identity orientation in NED: body z points down, so a still accelerometer reads −g on z.
    let at_identity = simulate(&SimConfig {
        duration_secs: 0.1,
        ..config.clone()
    })
    .expect("valid");
    let a = at_identity.samples[0].accel_m_per_s2.expect("accel");
    assert!(close(a, Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_M_PER_S2)));
    // Flat with z up (roll 180°): +1 g on z, as the crate docs say.
    let flat_up = simulate(&SimConfig {
        duration_secs: 0.1,
        initial_earth_from_body: quat_from_ypr(0.0, 0.0, PI),
        ..config.clone()
    })
    .expect("valid");
    let a = flat_up.samples[0].accel_m_per_s2.expect("accel");
    assert!(close(a, Vector3::new(0.0, 0.0, STANDARD_GRAVITY_M_PER_S2)));
    // The field points north and down (positive NED z in the northern hemisphere).
    let b = config.field_ned_ut();
    assert!(b.x > 0.0 && b.y.abs() < 1e-12 && b.z > 0.0);
    assert!((b.z.atan2(b.x) - 67f64.to_radians()).abs() < 1e-12);
    // And TRIAD on those readings gives the orientation back.
    let s = flat_up.samples[0];
    let q = initial_earth_from_body(s.accel_m_per_s2.expect("a"), s.mag_ut).expect("usable");
    assert!(q.angle_to(&quat_from_ypr(0.0, 0.0, PI)) < 1e-12);
}

#[test]
fn yaw_pitch_roll_is_intrinsic_zyx() {
    let (yaw, pitch, roll) = (0.4, -0.9, 2.2);
    let q = quat_from_ypr(yaw, pitch, roll);
    let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch);
    let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
    assert!(q.angle_to(&(rz * ry * rx)) < 1e-15);
    // nalgebra's from_euler_angles(roll, pitch, yaw) is the same sequence.
    assert!(q.angle_to(&UnitQuaternion::from_euler_angles(roll, pitch, yaw)) < 1e-15);
    let e = ypr_from_quat(&q);
    assert!((e.yaw_rad - yaw).abs() < 1e-14);
    assert!((e.pitch_rad - pitch).abs() < 1e-14);
    assert!((e.roll_rad - roll).abs() < 1e-14);
    assert!(!e.gimbal_lock);
}

#[test]
fn yaw_pitch_roll_round_trips_and_survives_gimbal_lock() {
    let mut worst_angles = 0.0_f64;
    let mut worst_rotation = 0.0_f64;
    let step = 15f64.to_radians();
    let near = 0.001f64.to_radians();
    let pitches: Vec<f64> = (-6..=6)
        .map(|i| f64::from(i) * step)
        .chain([FRAC_PI_2 - near, -FRAC_PI_2 + near, near, -near])
        .collect();
    for iy in -11..=12 {
        for &pitch in &pitches {
            for ir in -11..=12 {
                let (yaw, roll) = (f64::from(iy) * step, f64::from(ir) * step);
                let q = quat_from_ypr(yaw, pitch, roll);
                let e = ypr_from_quat(&q);
                assert!(e.yaw_rad.is_finite() && e.pitch_rad.is_finite() && e.roll_rad.is_finite());
                let back = quat_from_ypr(e.yaw_rad, e.pitch_rad, e.roll_rad);
                worst_rotation = worst_rotation.max(back.angle_to(&q));
                if pitch.abs() < FRAC_PI_2 - 1e-9 {
                    assert!(!e.gimbal_lock);
                    let wrap = |a: f64| (a + PI).rem_euclid(2.0 * PI) - PI;
                    let d = [
                        wrap(e.yaw_rad - yaw),
                        e.pitch_rad - pitch,
                        wrap(e.roll_rad - roll),
                    ];
                    worst_angles = worst_angles.max(d.iter().fold(0.0, |m, x| m.max(x.abs())));
                } else {
                    assert!(e.gimbal_lock, "pitch {pitch}");
                    assert_eq!(e.roll_rad.to_bits(), 0.0_f64.to_bits(), "documented choice");
                }
            }
        }
    }
    println!("ypr round trip: angles {worst_angles:e} rad, rotation {worst_rotation:e} rad");
    assert!(worst_rotation < 1e-14);
    // Angles 0.001° from the lock are ill-conditioned by 1/cos(pitch) ≈ 6e4: allow 1e-10.
    assert!(worst_angles < 1e-10);
}

#[test]
fn matrix_to_quaternion_is_robust_at_180_degrees() {
    for axis in [
        Vector3::x_axis(),
        Vector3::y_axis(),
        Vector3::z_axis(),
        nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)),
    ] {
        for angle in [0.0, 1e-9, 1.0, PI - 1e-9, PI] {
            let q = UnitQuaternion::from_axis_angle(&axis, angle);
            let back = quat_from_matrix(&matrix_from_quat(&q));
            assert!(back.angle_to(&q) < 1e-12, "axis {axis:?} angle {angle}");
            assert!(back.w >= 0.0, "canonical sign");
        }
    }
}
