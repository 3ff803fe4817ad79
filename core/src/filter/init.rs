//! Orientation from a single accelerometer (+ magnetometer) reading.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

fn finite_nonzero(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (v.iter().all(|x| x.is_finite()) && n > 1e-12 && n.is_finite()).then(|| v / n)
}

/// Roll and pitch from the accelerometer alone (yaw 0), `earth_from_body` in NED.
///
/// The specific force at rest is `f_body = body_from_earth·(0, 0, −g)`, so with intrinsic Z-Y-X
/// angles `pitch = atan2(f_x, √(f_y² + f_z²))` and `roll = atan2(−f_y, −f_z)`. `None` if
/// `accel_m_per_s2` is zero or not finite.
pub fn earth_from_body_from_tilt(accel_m_per_s2: Vector3<f64>) -> Option<UnitQuaternion<f64>> {
    let f = finite_nonzero(&accel_m_per_s2)?;
    let pitch = f.x.atan2(f.y.hypot(f.z));
    let roll = (-f.y).atan2(-f.z);
    Some(crate::rotation::quat_from_ypr(0.0, pitch, roll))
}

/// Orientation of a still device from accelerometer and magnetometer (TRIAD / eCompass),
/// `earth_from_body` in NED with north = magnetic north.
///
/// Down is `−accel/|accel|` (the accelerometer reads up); east is `down × mag` normalised; north
/// is `east × down`. The rows of `earth_from_body` are these three body-frame vectors. Without a
/// usable `mag_ut` (missing, non-finite, zero or parallel to gravity) the heading is 0
/// ([`earth_from_body_from_tilt`]). `None` only if the accelerometer is zero or not finite.
pub fn initial_earth_from_body(
    accel_m_per_s2: Vector3<f64>,
    mag_ut: Option<Vector3<f64>>,
) -> Option<UnitQuaternion<f64>> {
    let down = -finite_nonzero(&accel_m_per_s2)?;
    let Some(m) = mag_ut.as_ref().and_then(finite_nonzero) else {
        return earth_from_body_from_tilt(accel_m_per_s2);
    };
    let east = down.cross(&m);
    let Some(east) = (east.norm() > 1e-6).then(|| east.normalize()) else {
        return earth_from_body_from_tilt(accel_m_per_s2);
    };
    let north = east.cross(&down);
    let earth_from_body =
        Matrix3::from_rows(&[north.transpose(), east.transpose(), down.transpose()]);
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(earth_from_body),
    ))
}
