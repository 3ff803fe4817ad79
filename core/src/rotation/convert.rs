//! Every representation of one rotation at once (what `imulab convert` prints and the Learn
//! mode shows), serialisable to the JSON layout of issue 3.

use super::{
    EulerKind, EulerSequence, RotationError, axis_angle_from_quat, euler_from_quat,
    matrix_from_quat, quat_to_wxyz, rotation_vector_from_quat,
};
use nalgebra::{Quaternion, UnitQuaternion};
use serde::ser::{Serialize, SerializeMap, Serializer};

/// One value per Euler sequence, serialised as a JSON object keyed by the sequence name in the
/// order of [`EulerSequence::ALL`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerSequence<T>(pub [T; 12]);

impl<T> PerSequence<T> {
    /// The value of one sequence.
    pub fn get(&self, sequence: EulerSequence) -> &T {
        let i = EulerSequence::ALL
            .iter()
            .position(|s| *s == sequence)
            .unwrap_or(0);
        &self.0[i]
    }
}

impl<T: Serialize> Serialize for PerSequence<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(12))?;
        for (seq, v) in EulerSequence::ALL.iter().zip(&self.0) {
            map.serialize_entry(seq.name(), v)?;
        }
        map.end()
    }
}

/// Intrinsic and extrinsic values.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ByKind<T> {
    /// About the moving axes.
    pub intrinsic: T,
    /// About the fixed axes.
    pub extrinsic: T,
}

/// Axis and angle for display.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AxisAngleDeg {
    /// Unit axis.
    pub axis: [f64; 3],
    /// Angle in degrees, `[0, 180]`.
    pub angle_deg: f64,
}

/// All representations of one rotation `earth_from_body`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Representations {
    /// Canonical quaternion (w ≥ 0), scalar first.
    pub quaternion_wxyz: [f64; 4],
    /// Rotation matrix `earth_from_body`, row-major.
    pub earth_from_body: [[f64; 3]; 3],
    /// Its transpose `body_from_earth` (the seed's frame-rotation matrix `C`).
    pub body_from_earth: [[f64; 3]; 3],
    /// Axis and angle (degrees).
    pub axis_angle: AxisAngleDeg,
    /// Rotation vector, radians.
    pub rotation_vector_rad: [f64; 3],
    /// Euler angles in degrees, all 12 sequences, intrinsic and extrinsic.
    pub euler_deg: ByKind<PerSequence<[f64; 3]>>,
    /// Whether each Euler triplet is at gimbal lock.
    pub gimbal_lock: ByKind<PerSequence<bool>>,
}

impl Representations {
    /// Every representation of `earth_from_body`.
    pub fn from_quat(earth_from_body: &UnitQuaternion<f64>) -> Self {
        let q = super::canonical(earth_from_body);
        let m = matrix_from_quat(&q);
        let aa = axis_angle_from_quat(&q);
        let rv = rotation_vector_from_quat(&q);
        let euler = |kind| EulerSequence::ALL.map(|s| euler_from_quat(&q, s, kind));
        let (ei, ee) = (euler(EulerKind::Intrinsic), euler(EulerKind::Extrinsic));
        Self {
            quaternion_wxyz: quat_to_wxyz(&q),
            earth_from_body: m,
            body_from_earth: super::frame::transpose(&m),
            axis_angle: AxisAngleDeg {
                axis: [aa.axis.x, aa.axis.y, aa.axis.z],
                angle_deg: aa.angle_rad.to_degrees(),
            },
            rotation_vector_rad: [rv.x, rv.y, rv.z],
            euler_deg: ByKind {
                intrinsic: PerSequence(ei.map(|e| e.to_degrees())),
                extrinsic: PerSequence(ee.map(|e| e.to_degrees())),
            },
            gimbal_lock: ByKind {
                intrinsic: PerSequence(ei.map(|e| e.gimbal_lock)),
                extrinsic: PerSequence(ee.map(|e| e.gimbal_lock)),
            },
        }
    }
}

/// A unit quaternion from scalar-first components that need not be unit: returns it normalised
/// together with the input's norm (so a caller can warn when `|norm − 1|` is not small). Zero or
/// non-finite components are an error.
pub fn normalised_quat_from_wxyz(
    wxyz: [f64; 4],
) -> Result<(UnitQuaternion<f64>, f64), RotationError> {
    if !wxyz.iter().all(|x| x.is_finite()) {
        return Err(RotationError::NotFinite { what: "quaternion" });
    }
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let norm = q.norm();
    if !(norm > 1e-12 && norm.is_finite()) {
        return Err(RotationError::ZeroAxis { norm });
    }
    Ok((UnitQuaternion::new_unchecked(q / norm), norm))
}
