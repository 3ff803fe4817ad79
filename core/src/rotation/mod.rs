//! Orientation representations and the conversions between them.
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
//! - [`AxisAngle`], rotation vectors, [`quat_exp`] / [`quat_log`], [`slerp`],
//!   [`angular_distance_rad`], [`canonical`] sign and [`unwrap_signs`] for time series.
//! - [`frame`]: the passive `C` matrices of NXP's Sensor Fusion Library user guide
//!   (`body_from_earth`) and their relation to the active ones; [`ops`]: the user guide's
//!   Table 26 operations with countable arithmetic;
//!   [`convert::Representations`]: everything at once, as `imulab convert` prints it.
//!
//! **Active vs passive.** imulab's rotations are active: `earth_from_body` turns the earth axes
//! onto the body axes and maps a vector's body coordinates to its earth coordinates. A *frame*
//! (passive) rotation matrix of the same motion, as in NXP's Sensor Fusion Library user guide,
//! section 10.1 (Euler angles and rotation matrices) (`A_body = C·A_earth`), is the transpose:
//! `C = body_from_earth`.
//!
//! **Composition.** `q = q2 ⊗ q1` applies `q1` first, then `q2` (both about the fixed frame);
//! equivalently `a_from_c = a_from_b ⊗ b_from_c`.

mod algebra;
mod axis_angle;
pub mod convert;
mod euler;
pub mod frame;
mod matrix;
pub mod ops;
mod ypr;

pub use algebra::{
    angular_distance_rad, canonical, conjugate, continuous_with, hamilton_product, inverse,
    quat_exp, quat_log, rotate_vector_qvq, slerp, unwrap_signs,
};
pub use axis_angle::{
    AxisAngle, axis_angle_between, axis_angle_from_quat, quat_from_axis_angle,
    quat_from_rotation_vector, rotation_vector_from_quat,
};
pub use euler::{
    EulerAngles, EulerKind, EulerSequence, UnknownEulerSequence, axis_rotation, euler_from_quat,
    intermediate_frames, lerp_euler, quat_from_euler, rotation_axes_earth,
};
pub use matrix::{checked_quat_from_matrix, matrix_from_quat, quat_from_matrix};
pub use ypr::{GIMBAL_LOCK_THRESHOLD_RAD, YawPitchRoll, quat_from_ypr, ypr_from_quat};

use nalgebra::{Quaternion, UnitQuaternion};
use thiserror::Error;

/// Why a conversion was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RotationError {
    /// An input had a NaN or infinite component.
    #[error("{what} has a non-finite component")]
    NotFinite {
        /// Which input.
        what: &'static str,
    },
    /// A rotation axis or quaternion of (near) zero length.
    #[error("rotation axis or quaternion has length {norm}, cannot normalise")]
    ZeroAxis {
        /// Its length.
        norm: f64,
    },
    /// A matrix that is not a rotation within the tolerance.
    #[error(
        "not a rotation matrix: max |transpose(M)·M − I| = {orthogonality_error:.3e}, det = {determinant:.6} (tolerance {tolerance:e})"
    )]
    NotARotation {
        /// Largest entry of `|MᵀM − I|`.
        orthogonality_error: f64,
        /// Determinant (must be +1).
        determinant: f64,
        /// The tolerance used.
        tolerance: f64,
    },
}
/// Build a unit quaternion from scalar-first components `[w, x, y, z]` (normalised).
///
/// nalgebra's `Quaternion::new(w, i, j, k)` takes scalar first but *stores* `[i, j, k, w]`;
/// this function is the one place that order is crossed. A zero or non-finite input gives a
/// non-finite quaternion (no panic); validate user input with
/// [`convert::normalised_quat_from_wxyz`], which also reports the input's norm.
pub fn quat_from_wxyz(wxyz: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]))
}

/// Scalar-first components `[w, x, y, z]` of a unit quaternion.
pub fn quat_to_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}
