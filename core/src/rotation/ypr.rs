//! Yaw, pitch, roll: the intrinsic Z-Y-X ("aerospace") Euler sequence.

use nalgebra::{UnitQuaternion, Vector3};

/// How close (radians) the pitch must be to ±90° for [`ypr_from_quat`] to treat the orientation
/// as gimbal-locked: roll is then set to 0 and yaw carries the whole rotation about the vertical.
/// About 5.7e-6°; the rotation is still reproduced to within about this angle.
pub const GIMBAL_LOCK_THRESHOLD_RAD: f64 = 1e-7;

/// Intrinsic Z-Y-X Euler angles, radians: `earth_from_body = Rz(yaw)·Ry(pitch)·Rx(roll)`.
///
/// In NED: yaw is the heading (0 north, +90° east), pitch is nose up positive, roll is right wing
/// down positive. Ranges: yaw and roll in `(−π, π]`, pitch in `[−π/2, π/2]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YawPitchRoll {
    /// Rotation about the earth z axis (first, applied to the earth axes), radians.
    pub yaw_rad: f64,
    /// Rotation about the once-rotated y axis, radians, in `[−π/2, π/2]`.
    pub pitch_rad: f64,
    /// Rotation about the body x axis (last), radians.
    pub roll_rad: f64,
    /// Pitch within [`GIMBAL_LOCK_THRESHOLD_RAD`] of ±90°: roll was set to 0.
    pub gimbal_lock: bool,
}

impl YawPitchRoll {
    /// `[yaw, pitch, roll]` in degrees (for display).
    pub fn to_degrees(&self) -> [f64; 3] {
        [
            self.yaw_rad.to_degrees(),
            self.pitch_rad.to_degrees(),
            self.roll_rad.to_degrees(),
        ]
    }

    /// Distance of the pitch from gimbal lock (±90°), radians, in `[0, π/2]` (for a proximity
    /// meter).
    pub fn gimbal_lock_distance_rad(&self) -> f64 {
        std::f64::consts::FRAC_PI_2 - self.pitch_rad.abs()
    }
}

/// `earth_from_body = Rz(yaw)·Ry(pitch)·Rx(roll)`, angles in radians.
pub fn quat_from_ypr(yaw_rad: f64, pitch_rad: f64, roll_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_rad)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll_rad)
}

/// Yaw, pitch, roll of `earth_from_body` (intrinsic Z-Y-X). Never NaN for a finite input; at
/// and within [`GIMBAL_LOCK_THRESHOLD_RAD`] of pitch ±90° roll is set to 0 (yaw carries the
/// whole rotation about the vertical) and `gimbal_lock` is set. Computed from the quaternion's
/// components (no `asin`, see [`super::euler_from_quat`]), so it stays accurate near ±90°.
pub fn ypr_from_quat(earth_from_body: &UnitQuaternion<f64>) -> YawPitchRoll {
    let e = super::euler_from_quat(
        earth_from_body,
        super::EulerSequence::ZYX,
        super::EulerKind::Intrinsic,
    );
    YawPitchRoll {
        yaw_rad: e.angles_rad[0],
        pitch_rad: e.angles_rad[1],
        roll_rad: e.angles_rad[2],
        gimbal_lock: e.gimbal_lock,
    }
}
