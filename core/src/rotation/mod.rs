//! Orientation representations (issue 3 grows this into the full set).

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
