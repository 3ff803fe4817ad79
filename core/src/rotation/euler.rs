//! Euler angles in all 12 sequences (6 Tait–Bryan, 6 proper), intrinsic or extrinsic.
//!
//! Meaning, for a sequence of axes `(i, j, k)` and angles `(a, b, c)` in radians (active
//! rotations, `earth_from_body`):
//! - **intrinsic** (about the moving axes: first `i`, then the once-rotated `j`, then the twice-
//!   rotated `k`): `earth_from_body = R_i(a)·R_j(b)·R_k(c)`. Intrinsic `ZYX` is yaw, pitch, roll.
//! - **extrinsic** (about the fixed earth axes: first `i`, then `j`, then `k`):
//!   `earth_from_body = R_k(c)·R_j(b)·R_i(a)`. Extrinsic `(i, j, k)` with `(a, b, c)` is the same
//!   rotation as intrinsic `(k, j, i)` with `(c, b, a)`.
//!
//! Extraction ([`euler_from_quat`]) uses the direct quaternion method of Bernardes & Viollet
//! ("Quaternion to Euler angles conversion: a direct, general and computationally efficient
//! method", `PLoS ONE` 17(11), 2022), which works on the quaternion's components (no matrix, no
//! `asin`), so it stays accurate near gimbal lock. Principal ranges: first and third angle in
//! `(−π, π]`; middle angle in `[−π/2, π/2]` (Tait–Bryan) or `[0, π]` (proper). At and within
//! [`GIMBAL_LOCK_THRESHOLD_RAD`] of gimbal lock (middle angle ±π/2 for Tait–Bryan, 0 or π for
//! proper) the first and third axes coincide: the **third** angle is set to 0, the first carries
//! the whole rotation about that axis, and `gimbal_lock` is set. Never NaN for a finite input.

use super::GIMBAL_LOCK_THRESHOLD_RAD;
use nalgebra::{Quaternion, UnitQuaternion};
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;
use std::str::FromStr;

/// The order of the three rotation axes, named by the axes in the order they are applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum EulerSequence {
    /// Tait–Bryan x, y, z.
    XYZ,
    /// Tait–Bryan x, z, y.
    XZY,
    /// Tait–Bryan y, x, z.
    YXZ,
    /// Tait–Bryan y, z, x.
    YZX,
    /// Tait–Bryan z, x, y.
    ZXY,
    /// Tait–Bryan z, y, x (intrinsic: yaw, pitch, roll — the aerospace sequence).
    ZYX,
    /// Proper x, y, x.
    XYX,
    /// Proper x, z, x.
    XZX,
    /// Proper y, x, y.
    YXY,
    /// Proper y, z, y.
    YZY,
    /// Proper z, x, z.
    ZXZ,
    /// Proper z, y, z.
    ZYZ,
}

/// Whether the axes move with the body (intrinsic) or stay with the earth (extrinsic).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum EulerKind {
    /// About the moving (body) axes: `R_i(a)·R_j(b)·R_k(c)`.
    Intrinsic,
    /// About the fixed (earth) axes: `R_k(c)·R_j(b)·R_i(a)`.
    Extrinsic,
}

/// A sequence name that is not one of the 12.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown Euler sequence `{name}` (expected one of XYZ XZY YXZ YZX ZXY ZYX XYX XZX YXY YZY ZXZ ZYZ)"
)]
pub struct UnknownEulerSequence {
    /// What was given.
    pub name: String,
}

impl EulerSequence {
    /// All 12 sequences: the 6 Tait–Bryan, then the 6 proper ones.
    pub const ALL: [Self; 12] = [
        Self::XYZ,
        Self::XZY,
        Self::YXZ,
        Self::YZX,
        Self::ZXY,
        Self::ZYX,
        Self::XYX,
        Self::XZX,
        Self::YXY,
        Self::YZY,
        Self::ZXZ,
        Self::ZYZ,
    ];

    /// The axes in order of application, `0 = x`, `1 = y`, `2 = z`.
    pub fn axes(self) -> [usize; 3] {
        match self {
            Self::XYZ => [0, 1, 2],
            Self::XZY => [0, 2, 1],
            Self::YXZ => [1, 0, 2],
            Self::YZX => [1, 2, 0],
            Self::ZXY => [2, 0, 1],
            Self::ZYX => [2, 1, 0],
            Self::XYX => [0, 1, 0],
            Self::XZX => [0, 2, 0],
            Self::YXY => [1, 0, 1],
            Self::YZY => [1, 2, 1],
            Self::ZXZ => [2, 0, 2],
            Self::ZYZ => [2, 1, 2],
        }
    }

    /// The sequence with the given axes, if it is one of the 12.
    pub fn from_axes(axes: [usize; 3]) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.axes() == axes)
    }

    /// The name, e.g. `"ZYX"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::XYZ => "XYZ",
            Self::XZY => "XZY",
            Self::YXZ => "YXZ",
            Self::YZX => "YZX",
            Self::ZXY => "ZXY",
            Self::ZYX => "ZYX",
            Self::XYX => "XYX",
            Self::XZX => "XZX",
            Self::YXY => "YXY",
            Self::YZY => "YZY",
            Self::ZXZ => "ZXZ",
            Self::ZYZ => "ZYZ",
        }
    }

    /// Proper Euler (first axis = third axis) rather than Tait–Bryan.
    pub fn is_proper(self) -> bool {
        let a = self.axes();
        a[0] == a[2]
    }

    /// The same axes in reverse order (`ZYX` → `XYZ`).
    #[must_use]
    pub fn reversed(self) -> Self {
        let a = self.axes();
        Self::from_axes([a[2], a[1], a[0]]).unwrap_or(self)
    }
}

impl fmt::Display for EulerSequence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EulerSequence {
    type Err = UnknownEulerSequence;

    /// Parse a name such as `ZYX` or `zxz` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let upper = s.trim().to_ascii_uppercase();
        Self::ALL
            .into_iter()
            .find(|q| q.name() == upper)
            .ok_or_else(|| UnknownEulerSequence { name: s.to_owned() })
    }
}

/// Euler angles of one sequence and kind, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerAngles {
    /// The axis order.
    pub sequence: EulerSequence,
    /// Intrinsic or extrinsic.
    pub kind: EulerKind,
    /// The angles `(a, b, c)` in the order of application, radians.
    pub angles_rad: [f64; 3],
    /// At or within [`GIMBAL_LOCK_THRESHOLD_RAD`] of gimbal lock: the third angle was set to 0.
    pub gimbal_lock: bool,
}

impl EulerAngles {
    /// The angles in degrees (for display).
    pub fn to_degrees(&self) -> [f64; 3] {
        self.angles_rad.map(f64::to_degrees)
    }

    /// Distance of the middle angle from gimbal lock, radians, in `[0, π/2]` (for a proximity
    /// meter): `π/2 − |b|` for Tait–Bryan, `min(b, π − b)` for proper sequences.
    pub fn gimbal_lock_distance_rad(&self) -> f64 {
        let b = self.angles_rad[1];
        if self.sequence.is_proper() {
            b.min(PI - b).max(0.0)
        } else {
            (FRAC_PI_2 - b.abs()).max(0.0)
        }
    }

    /// The rotation these angles describe, `earth_from_body`.
    pub fn to_quat(&self) -> UnitQuaternion<f64> {
        quat_from_euler(self.sequence, self.kind, self.angles_rad)
    }
}

/// The elementary rotation by `angle_rad` about axis `axis` (0 = x, 1 = y, 2 = z).
pub fn axis_rotation(axis: usize, angle_rad: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle_rad).sin_cos();
    let mut v = [0.0; 3];
    v[axis.min(2)] = s;
    UnitQuaternion::new_unchecked(Quaternion::new(c, v[0], v[1], v[2]))
}

/// `earth_from_body` for Euler angles `(a, b, c)` (radians) of `sequence` and `kind` (see the
/// module docs for the meaning).
pub fn quat_from_euler(
    sequence: EulerSequence,
    kind: EulerKind,
    angles_rad: [f64; 3],
) -> UnitQuaternion<f64> {
    let [i, j, k] = sequence.axes();
    let [a, b, c] = angles_rad;
    let q = match kind {
        EulerKind::Intrinsic => axis_rotation(i, a) * axis_rotation(j, b) * axis_rotation(k, c),
        EulerKind::Extrinsic => axis_rotation(k, c) * axis_rotation(j, b) * axis_rotation(i, a),
    };
    UnitQuaternion::new_normalize(q.into_inner())
}

/// Wrap an angle into `(−π, π]`.
fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w <= -PI { w + 2.0 * PI } else { w }
}

/// Euler angles of `earth_from_body` in `sequence` and `kind`; see the module docs for ranges
/// and the gimbal-lock rule.
pub fn euler_from_quat(
    earth_from_body: &UnitQuaternion<f64>,
    sequence: EulerSequence,
    kind: EulerKind,
) -> EulerAngles {
    // The direct method is formulated for extrinsic angles; intrinsic (i, j, k) with (a, b, c)
    // is extrinsic (k, j, i) with (c, b, a).
    let ext_sequence = match kind {
        EulerKind::Extrinsic => sequence,
        EulerKind::Intrinsic => sequence.reversed(),
    };
    let [i, j, k0] = ext_sequence.axes();
    let proper = i == k0;
    let k = if proper { 3 - i - j } else { k0 };
    // +1 for an even permutation (i, j, k) of (x, y, z), −1 for an odd one.
    let sign = {
        let (i, j, k) = (i as i32, j as i32, k as i32);
        f64::from((i - j) * (j - k) * (k - i) / 2)
    };
    let q = earth_from_body.quaternion();
    let v = [q.i, q.j, q.k];
    let w = q.w;
    let (a, b, c, d) = if proper {
        (w, v[i], v[j], v[k] * sign)
    } else {
        (w - v[j], v[i] + v[k] * sign, v[j] + w, v[k] * sign - v[i])
    };
    // Middle angle in [0, π] before the Tait–Bryan shift.
    let middle = 2.0 * c.hypot(d).atan2(a.hypot(b));
    let locked = middle <= GIMBAL_LOCK_THRESHOLD_RAD || (PI - middle) <= GIMBAL_LOCK_THRESHOLD_RAD;
    let middle_out = if proper { middle } else { middle - FRAC_PI_2 };

    // Extrinsic angles (first, middle, third) in the order of application.
    let ext = if locked {
        [0.0, middle_out, 0.0]
    } else {
        let half_sum = b.atan2(a);
        let half_diff = d.atan2(c);
        let first = half_sum - half_diff;
        let mut third = half_sum + half_diff;
        if !proper {
            third *= sign;
        }
        [wrap_pi(first), middle_out, wrap_pi(third)]
    };
    let mut angles = match kind {
        EulerKind::Extrinsic => ext,
        EulerKind::Intrinsic => [ext[2], ext[1], ext[0]],
    };
    if locked {
        // Third angle 0 (in the caller's kind); the first carries the rotation about the shared
        // axis: solve it from what is left of the quaternion after the middle rotation.
        let [ai, aj, _] = sequence.axes();
        let middle_rot = axis_rotation(aj, angles[1]);
        let rest = match kind {
            // q = R_i(a)·R_j(b)  ⇒  R_i(a) = q·R_j(b)⁻¹
            EulerKind::Intrinsic => earth_from_body * middle_rot.inverse(),
            // q = R_j(b)·R_i(a)  ⇒  R_i(a) = R_j(b)⁻¹·q
            EulerKind::Extrinsic => middle_rot.inverse() * earth_from_body,
        };
        let r = rest.quaternion();
        let component = [r.i, r.j, r.k][ai];
        angles[0] = wrap_pi(2.0 * component.atan2(r.w));
        angles[2] = 0.0;
    }
    EulerAngles {
        sequence,
        kind,
        angles_rad: angles,
        gimbal_lock: locked,
    }
}

/// The orientations after the first, second and third elementary rotation of an Euler triplet
/// (`earth_from_body` of the intermediate frames; the last is the full rotation), for drawing
/// the intermediate frames. Intrinsic: `R_i(a)`, `R_i(a)·R_j(b)`, `R_i(a)·R_j(b)·R_k(c)`;
/// extrinsic: `R_i(a)`, `R_j(b)·R_i(a)`, `R_k(c)·R_j(b)·R_i(a)`.
pub fn intermediate_frames(
    sequence: EulerSequence,
    kind: EulerKind,
    angles_rad: [f64; 3],
) -> [UnitQuaternion<f64>; 3] {
    let [i, j, k] = sequence.axes();
    let [a, b, c] = angles_rad;
    let (r1, r2, r3) = (
        axis_rotation(i, a),
        axis_rotation(j, b),
        axis_rotation(k, c),
    );
    match kind {
        EulerKind::Intrinsic => [r1, r1 * r2, r1 * r2 * r3],
        EulerKind::Extrinsic => [r1, r2 * r1, r3 * r2 * r1],
    }
}

/// The three rotation axes (unit vectors in the earth frame) of an Euler triplet, as gimbal
/// rings show them: intrinsic — `e_i`, `R_i(a)·e_j`, `R_i(a)·R_j(b)·e_k` (each axis is carried
/// by the rotations before it); extrinsic — the fixed `e_i`, `e_j`, `e_k`. At gimbal lock the
/// first and third coincide (or are opposite).
pub fn rotation_axes_earth(
    sequence: EulerSequence,
    kind: EulerKind,
    angles_rad: [f64; 3],
) -> [nalgebra::Vector3<f64>; 3] {
    let [i, j, k] = sequence.axes();
    let e = |n: usize| {
        let mut v = nalgebra::Vector3::zeros();
        v[n.min(2)] = 1.0;
        v
    };
    match kind {
        EulerKind::Intrinsic => {
            let r1 = axis_rotation(i, angles_rad[0]);
            let r12 = r1 * axis_rotation(j, angles_rad[1]);
            [e(i), r1 * e(j), r12 * e(k)]
        }
        EulerKind::Extrinsic => [e(i), e(j), e(k)],
    }
}

/// Naive Euler-angle interpolation, for comparison with [`super::slerp`] in teaching: each angle
/// is interpolated linearly, `(1 − t)·from + t·to` (no wrapping), and the result converted to a
/// rotation. Unlike slerp its path is not the shortest arc and its angular rate is not constant.
pub fn lerp_euler(
    sequence: EulerSequence,
    kind: EulerKind,
    from_rad: [f64; 3],
    to_rad: [f64; 3],
    t: f64,
) -> UnitQuaternion<f64> {
    let angles = std::array::from_fn(|i| (1.0 - t) * from_rad[i] + t * to_rad[i]);
    quat_from_euler(sequence, kind, angles)
}
