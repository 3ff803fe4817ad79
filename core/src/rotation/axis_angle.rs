//! Axis-angle and rotation vector, and the dot/cross-product identities of NXP's Sensor Fusion
//! Library user guide, section 10.2 (quaternions), Eqns. 19–22.

use super::RotationError;
use super::algebra::{canonical, quat_exp};
use nalgebra::{Unit, UnitQuaternion, Vector3};

/// A rotation by `angle_rad` (right-hand rule) about the unit `axis`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisAngle {
    /// Unit rotation axis (in the frame the rotation acts in: earth frame for `earth_from_body`).
    pub axis: Vector3<f64>,
    /// Rotation angle, radians, in `[0, π]` when produced by [`axis_angle_from_quat`].
    pub angle_rad: f64,
}

/// `q = cos(α/2) + u·sin(α/2)` (section 10.2, Eqn. 3) for a non-zero finite `axis` (normalised
/// here) and finite `angle_rad`.
pub fn quat_from_axis_angle(
    axis: Vector3<f64>,
    angle_rad: f64,
) -> Result<UnitQuaternion<f64>, RotationError> {
    if !(axis.iter().all(|x| x.is_finite()) && angle_rad.is_finite()) {
        return Err(RotationError::NotFinite { what: "axis-angle" });
    }
    let norm = axis.norm();
    if norm < 1e-12 {
        return Err(RotationError::ZeroAxis { norm });
    }
    let unit = if norm.is_finite() {
        axis / norm
    } else {
        // The squares overflowed (components beyond 1.3e154): scale by the largest first.
        let scaled = axis / axis.amax();
        scaled / scaled.norm()
    };
    Ok(UnitQuaternion::from_axis_angle(
        &Unit::new_unchecked(unit),
        angle_rad,
    ))
}

/// Axis and angle of `q`: angle in `[0, π]` (from the canonical sign, `w ≥ 0`), computed as
/// `2·atan2(|q⃗|, w)` (accurate at every angle). For the identity the angle is 0 and the axis is
/// `x` (any axis would do).
pub fn axis_angle_from_quat(q: &UnitQuaternion<f64>) -> AxisAngle {
    let q = canonical(q);
    let im = q.imag();
    let s = im.norm();
    if s < 1e-300 {
        return AxisAngle {
            axis: Vector3::x(),
            angle_rad: 0.0,
        };
    }
    AxisAngle {
        axis: im / s,
        angle_rad: 2.0 * s.atan2(q.w),
    }
}

/// Rotation vector `axis·angle`, radians, length in `[0, π]`.
pub fn rotation_vector_from_quat(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let a = axis_angle_from_quat(q);
    a.axis * a.angle_rad
}

/// The rotation of a rotation vector (`axis·angle`, radians): `exp(v/2)`. Any length is
/// accepted (lengths beyond π wrap around); non-finite components give an error.
pub fn quat_from_rotation_vector(v: Vector3<f64>) -> Result<UnitQuaternion<f64>, RotationError> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(RotationError::NotFinite {
            what: "rotation vector",
        });
    }
    Ok(quat_exp(v * 0.5))
}

/// The rotation that turns direction `u` into direction `v` about `u × v` (section 10.2,
/// Eqns. 19–22): `cos α = u·v/(|u||v|)`, `n = u × v/(|u||v| sin α)`, with
/// `α = atan2(|u × v|, u·v)` for accuracy. For opposite directions any axis perpendicular to `u`
/// is used. `None` if either is zero or not finite.
pub fn axis_angle_between(u: Vector3<f64>, v: Vector3<f64>) -> Option<AxisAngle> {
    let (nu, nv) = (u.norm(), v.norm());
    if !(nu.is_finite() && nv.is_finite() && nu > 0.0 && nv > 0.0) {
        return None;
    }
    let (u, v) = (u / nu, v / nv);
    let cross = u.cross(&v);
    let sin = cross.norm();
    let cos = u.dot(&v);
    let angle_rad = sin.atan2(cos);
    let axis = if sin > 1e-12 {
        cross / sin
    } else {
        // Parallel or opposite: any axis perpendicular to u.
        let helper = if u.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        u.cross(&helper).normalize()
    };
    Some(AxisAngle { axis, angle_rad })
}
