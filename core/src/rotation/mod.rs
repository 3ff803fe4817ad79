//! Orientation representations (issue 3 grows this into the full set).
//!
//! Conventions (see the crate docs): Hamilton quaternions, scalar first `[w, x, y, z]` in every
//! external form; rotations are named for what they map, `earth_from_body * v_body = v_earth`,
//! and act *actively* on coordinates; the earth frame is NED unless stated. Angles in radians.
//!
//! - [`quat_from_wxyz`] / [`quat_to_wxyz`]: the only crossing of nalgebra's `[x, y, z, w]`
//!   storage order.
//! - [`matrix_from_quat`] / [`quat_from_matrix`]: 3×3 rotation matrices, row-major
//!   `[[f64; 3]; 3]` (`m[row][col]`), same mapping as the quaternion.
//! - [`ypr_from_quat`] / [`quat_from_ypr`]: yaw, pitch, roll of the intrinsic Z-Y-X (aerospace)
//!   sequence, `earth_from_body = Rz(yaw)·Ry(pitch)·Rx(roll)`.
//! - [`quat_from_euler`] / [`euler_from_quat`]: all 12 Euler sequences, intrinsic or extrinsic.

mod euler;
mod matrix;
mod ypr;

pub use euler::{
    EulerAngles, EulerKind, EulerSequence, UnknownEulerSequence, axis_rotation, euler_from_quat,
    quat_from_euler,
};
pub use matrix::{matrix_from_quat, quat_from_matrix};
pub use ypr::{GIMBAL_LOCK_THRESHOLD_RAD, YawPitchRoll, quat_from_ypr, ypr_from_quat};

use nalgebra::{Quaternion, UnitQuaternion};

/// Build a unit quaternion from scalar-first components `[w, x, y, z]` (normalised).
///
/// nalgebra's `Quaternion::new(w, i, j, k)` takes scalar first but *stores* `[i, j, k, w]`;
/// this function is the one place that order is crossed.
pub fn quat_from_wxyz(wxyz: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]))
}

/// Scalar-first components `[w, x, y, z]` of a unit quaternion.
pub fn quat_to_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}
