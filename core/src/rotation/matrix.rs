//! Rotation matrices, row-major `[[f64; 3]; 3]` (`m[row][col]`).

use nalgebra::{Quaternion, UnitQuaternion};

/// The rotation matrix of `q`, row-major: `m[row][col]`, mapping the same way as `q`
/// (`matrix_from_quat(earth_from_body)` is `earth_from_body` as a matrix).
///
/// In terms of `q = [w, x, y, z]` (NXP's Sensor Fusion Library user guide, section 10.2
/// (quaternions), Eqn. 18, correctly typeset):
/// ```text
/// [ 1−2(y²+z²)   2(xy−wz)     2(xz+wy)   ]
/// [ 2(xy+wz)     1−2(x²+z²)   2(yz−wx)   ]
/// [ 2(xz−wy)     2(yz+wx)     1−2(x²+y²) ]
/// ```
pub fn matrix_from_quat(q: &UnitQuaternion<f64>) -> [[f64; 3]; 3] {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// The unit quaternion of a rotation matrix (row-major), robust at every angle.
///
/// Shepperd's method: of `w, x, y, z` it first computes the largest in magnitude from the trace
/// and the diagonal (never dividing by a small number, unlike Eqn. 17 of the same section, which
/// divides by `4·q0` and fails near 180°), then the others from the off-diagonal sums and
/// differences. The result is normalised and has the canonical sign `w ≥ 0`. For a matrix that is
/// not exactly a rotation the result is the rotation of its nearest-quaternion reading; check
/// with a tolerance first where that matters. Non-finite entries give a non-finite quaternion.
pub fn quat_from_matrix(m: &[[f64; 3]; 3]) -> UnitQuaternion<f64> {
    let trace = m[0][0] + m[1][1] + m[2][2];
    let (w, x, y, z);
    if trace >= m[0][0] && trace >= m[1][1] && trace >= m[2][2] {
        let r = 0.5 * (1.0 + trace).max(0.0).sqrt();
        let s = 0.25 / r;
        w = r;
        x = (m[2][1] - m[1][2]) * s;
        y = (m[0][2] - m[2][0]) * s;
        z = (m[1][0] - m[0][1]) * s;
    } else if m[0][0] >= m[1][1] && m[0][0] >= m[2][2] {
        let r = 0.5 * (1.0 + m[0][0] - m[1][1] - m[2][2]).max(0.0).sqrt();
        let s = 0.25 / r;
        x = r;
        w = (m[2][1] - m[1][2]) * s;
        y = (m[0][1] + m[1][0]) * s;
        z = (m[0][2] + m[2][0]) * s;
    } else if m[1][1] >= m[2][2] {
        let r = 0.5 * (1.0 - m[0][0] + m[1][1] - m[2][2]).max(0.0).sqrt();
        let s = 0.25 / r;
        y = r;
        w = (m[0][2] - m[2][0]) * s;
        x = (m[0][1] + m[1][0]) * s;
        z = (m[1][2] + m[2][1]) * s;
    } else {
        let r = 0.5 * (1.0 - m[0][0] - m[1][1] + m[2][2]).max(0.0).sqrt();
        let s = 0.25 / r;
        z = r;
        w = (m[1][0] - m[0][1]) * s;
        x = (m[0][2] + m[2][0]) * s;
        y = (m[1][2] + m[2][1]) * s;
    }
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    UnitQuaternion::from_quaternion(Quaternion::new(sign * w, sign * x, sign * y, sign * z))
}

/// [`quat_from_matrix`] after checking that `m` is a rotation: finite, `max |MᵀM − I| ≤
/// tolerance` and `|det − 1| ≤ tolerance` (e.g. `1e-6` for typed input).
pub fn checked_quat_from_matrix(
    m: &[[f64; 3]; 3],
    tolerance: f64,
) -> Result<UnitQuaternion<f64>, super::RotationError> {
    if !m.iter().flatten().all(|x| x.is_finite()) {
        return Err(super::RotationError::NotFinite { what: "matrix" });
    }
    let mut orthogonality_error = 0.0_f64;
    for r in 0..3 {
        for c in 0..3 {
            let dot: f64 = (0..3).map(|k| m[k][r] * m[k][c]).sum();
            let target = if r == c { 1.0 } else { 0.0 };
            orthogonality_error = orthogonality_error.max((dot - target).abs());
        }
    }
    let determinant = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if orthogonality_error > tolerance || (determinant - 1.0).abs() > tolerance {
        return Err(super::RotationError::NotARotation {
            orthogonality_error,
            determinant,
            tolerance,
        });
    }
    Ok(quat_from_matrix(m))
}
