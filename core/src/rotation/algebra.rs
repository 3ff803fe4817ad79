//! Quaternion algebra as NXP's Sensor Fusion Library user guide, section 10.2 (quaternions),
//! writes it, on plain `[w, x, y, z]` arrays, plus slerp, exp/log, angular distance and the sign
//! conventions.
//!
//! nalgebra's `UnitQuaternion` does all of this internally; these functions spell out the
//! equations (for teaching, and as an independent check of nalgebra in the tests).

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Hamilton product `p·q` of scalar-first quaternions (the user guide's Eqn. 11):
/// `pq = p0q0 − p⃗·q⃗ + p0·q⃗ + q0·p⃗ + p⃗ × q⃗`. For rotations, `q2·q1` applies `q1` first.
pub fn hamilton_product(p: [f64; 4], q: [f64; 4]) -> [f64; 4] {
    super::ops::hamilton_product(p, q)
}

/// Conjugate `q* = q0 − i·q1 − j·q2 − k·q3` (Eqn. 12); `(pq)* = q*p*` (Eqn. 13),
/// `q + q* = 2q0` (Eqn. 14).
pub fn conjugate(q: [f64; 4]) -> [f64; 4] {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Inverse `q⁻¹ = q*/|q|²`; for a unit quaternion `q⁻¹ = q*` (Eqn. 15). `None` for a zero
/// or non-finite quaternion.
pub fn inverse(q: [f64; 4]) -> Option<[f64; 4]> {
    let n2 = q.iter().map(|x| x * x).sum::<f64>();
    (n2 > 0.0 && n2.is_finite()).then(|| conjugate(q).map(|x| x / n2))
}

/// Rotate `v` by the unit quaternion `q` as `W = q·V·q*` with `V = (0, v)` (section 10.2,
/// point 4): two Hamilton products. Same result as `q * v` and as the matrix of `q` times `v`.
pub fn rotate_vector_qvq(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    super::ops::rotate_vector_qvq(q, v)
}

/// The canonical sign of a rotation quaternion: `q` and `−q` are the same rotation
/// (Eqn. 16); the canonical one has `w ≥ 0` (for `w = 0`, the first non-zero of `x, y, z` is
/// positive). Use it for display and comparison, **not** for time series: flipping the sign when
/// `w` crosses 0 makes the components jump; use [`continuous_with`] there.
pub fn canonical(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let c = [q.w, q.i, q.j, q.k];
    let first = c.iter().copied().find(|x| *x != 0.0).unwrap_or(1.0);
    if first < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        *q
    }
}

/// `q` or `−q`, whichever is closer to `previous` (4-D dot product ≥ 0): the sign unwrapping
/// that keeps a time series of quaternions continuous for plots and interpolation (the
/// documented exception to [`canonical`]).
pub fn continuous_with(
    previous: &UnitQuaternion<f64>,
    q: &UnitQuaternion<f64>,
) -> UnitQuaternion<f64> {
    if previous.coords.dot(&q.coords) < 0.0 {
        UnitQuaternion::new_unchecked(-q.into_inner())
    } else {
        *q
    }
}

/// Make a whole series continuous in place (each element takes the sign closest to the one
/// before it; the first is left as it is).
pub fn unwrap_signs(series: &mut [UnitQuaternion<f64>]) {
    for k in 1..series.len() {
        series[k] = continuous_with(&series[k - 1], &series[k]);
    }
}

/// The rotation angle between two orientations, radians in `[0, π]`:
/// `2·atan2(|vec(a⁻¹b)|, |w(a⁻¹b)|)` (accurate for tiny and for near-π angles, unlike
/// `2·acos|⟨a, b⟩|`). Independent of the signs of `a` and `b`.
pub fn angular_distance_rad(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    let d = a.inverse() * b;
    2.0 * d.imag().norm().atan2(d.w.abs())
}

/// Quaternion exponential of the pure quaternion `(0, v)`: `(cos|v|, sin|v|·v/|v|)`.
/// A rotation by angle `θ` about unit axis `n` is `exp(θ/2·n)`.
/// Finite `v` of any length gives a finite unit quaternion (beyond `|v| ≈ 1.3e154` the squares
/// in `|v|` would overflow, so the length is then taken after scaling by the largest component).
pub fn quat_exp(v: Vector3<f64>) -> UnitQuaternion<f64> {
    let angle = v.norm();
    if angle.is_infinite() && v.iter().all(|x| x.is_finite()) {
        let largest = v.amax();
        let u = v / largest;
        let n = u.norm();
        let (s, c) = (largest * n).min(f64::MAX).sin_cos();
        return UnitQuaternion::new_normalize(Quaternion::new(
            c,
            s * u.x / n,
            s * u.y / n,
            s * u.z / n,
        ));
    }
    if angle < 1e-8 {
        // Below 1e-8, cos(a) = 1 − a²/2 and sin(a)/a = 1 − a²/6 both round to 1: the Taylor
        // terms are under half an ulp of 1, and `sin(a)/a` would only lose accuracy.
        UnitQuaternion::new_normalize(Quaternion::new(1.0, v.x, v.y, v.z))
    } else {
        let (s, c) = angle.sin_cos();
        let k = s / angle;
        UnitQuaternion::new_normalize(Quaternion::new(c, k * v.x, k * v.y, k * v.z))
    }
}

/// Quaternion logarithm of a unit quaternion: the pure quaternion's vector `v` with
/// `exp(v) = q`, taking the canonical sign first so `|v| ≤ π/2` (half the rotation angle).
/// `2·quat_log(q)` is the rotation vector.
pub fn quat_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = canonical(q);
    let im = q.imag();
    let s = im.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    let half_angle = s.atan2(q.w);
    im * (half_angle / s)
}

/// Spherical linear interpolation from `a` (`t = 0`) to `b` (`t = 1`) along the shorter arc,
/// constant angular rate in `t`; `t` outside `[0, 1]` extrapolates. Falls back to normalised
/// linear interpolation when `a` and `b` are within 1e-6 rad (where the two agree to rounding).
pub fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    let b = continuous_with(a, b);
    let d = a.inverse() * b;
    let half = d.imag().norm().atan2(d.w);
    if half < 5e-7 {
        let q = a.coords * (1.0 - t) + b.coords * t;
        return UnitQuaternion::new_normalize(Quaternion::from(q));
    }
    // a ⊗ (a⁻¹b)^t, with the power via exp/log.
    *a * quat_exp(quat_log(&d) * t)
}
