//! Every representation of one rotation at once (what `imulab convert` prints and the Learn
//! mode shows), serialisable to the JSON object `imulab convert` prints, and the parsing of
//! `imulab convert`'s input text ([`ConvertInput`], [`convert_input`]; degrees at that edge
//! only).

use super::{
    EulerKind, EulerSequence, RotationError, axis_angle_from_quat, checked_quat_from_matrix,
    euler_from_quat, matrix_from_quat, quat_from_axis_angle, quat_from_euler,
    quat_from_rotation_vector, quat_to_wxyz, rotation_vector_from_quat,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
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
    /// Its transpose `body_from_earth` (the frame-rotation matrix `C` of NXP's Sensor Fusion
    /// Library user guide, section 10.1 (Euler angles and rotation matrices)).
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

/// A `--matrix` must be a rotation within this (largest entry of `|MᵀM − I|`, and `det ≈ 1`).
pub const MATRIX_TOLERANCE: f64 = 1e-6;

/// A `--quat` whose norm differs from 1 by more than this gets a warning (it is normalised).
pub const QUAT_NORM_WARNING: f64 = 1e-6;

/// The one input of `imulab convert`, as typed.
#[derive(Clone, Debug, PartialEq)]
pub enum ConvertInput {
    /// `W,X,Y,Z`, scalar first.
    Quat(String),
    /// `m11,…,m33`, `earth_from_body`, row-major.
    Matrix(String),
    /// `SEQ:A1,A2,A3` in degrees, intrinsic or extrinsic.
    Euler {
        /// The text after `--euler`.
        text: String,
        /// About the fixed axes (`--extrinsic`).
        extrinsic: bool,
    },
    /// `X,Y,Z,DEG`.
    AxisAngle(String),
    /// `X,Y,Z` in radians.
    RotationVector(String),
}

/// The result of [`convert_input`]: the rotation's representations and warnings for the user.
#[derive(Clone, Debug)]
pub struct Converted {
    /// Every representation of the rotation.
    pub representations: Representations,
    /// Things the user should know (a quaternion that was not unit, …).
    pub warnings: Vec<String>,
}

/// Why `imulab convert`'s input was refused. Each message is one line and names the option.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ConvertError {
    /// Not the number of comma-separated fields the option takes.
    #[error("{option} takes {expected} comma-separated numbers, got {got} in {text:?}")]
    FieldCount {
        /// The option (`"--quat"`, …).
        option: &'static str,
        /// Numbers it takes.
        expected: usize,
        /// Fields given.
        got: usize,
        /// The text as given.
        text: String,
    },
    /// A field is not a number.
    #[error("{option}: value {position} ({field:?}) is not a number")]
    NotANumber {
        /// The option.
        option: &'static str,
        /// 1-based position of the field.
        position: usize,
        /// The field (trimmed).
        field: String,
    },
    /// A field is NaN or infinite.
    #[error("{option}: value {position} ({field}) is not finite")]
    NotFinite {
        /// The option.
        option: &'static str,
        /// 1-based position of the field.
        position: usize,
        /// The field (trimmed).
        field: String,
    },
    /// `--euler` without the `SEQ:` part.
    #[error("--euler takes SEQ:A1,A2,A3 (e.g. ZYX:30,10,5), got {text:?}")]
    EulerSyntax {
        /// The text as given.
        text: String,
    },
    /// An Euler sequence name that is not one of the 12.
    #[error(
        "--euler: unknown sequence {sequence:?}; use one of {}",
        EulerSequence::ALL.map(EulerSequence::name).join(", ")
    )]
    UnknownSequence {
        /// The name as given.
        sequence: String,
    },
    /// The numbers do not describe a rotation (zero axis or quaternion, not a rotation matrix).
    #[error("{option}: {source}")]
    Rotation {
        /// The option.
        option: &'static str,
        /// Why.
        source: RotationError,
    },
}

/// Parse `N` comma-separated finite numbers for option `option`.
fn numbers<const N: usize>(option: &'static str, text: &str) -> Result<[f64; N], ConvertError> {
    let fields: Vec<&str> = text.split(',').map(str::trim).collect();
    if fields.len() != N {
        return Err(ConvertError::FieldCount {
            option,
            expected: N,
            got: fields.len(),
            text: text.to_owned(),
        });
    }
    let mut out = [0.0; N];
    for (i, (slot, field)) in out.iter_mut().zip(&fields).enumerate() {
        let value: f64 = field.parse().map_err(|_| ConvertError::NotANumber {
            option,
            position: i + 1,
            field: (*field).to_owned(),
        })?;
        if !value.is_finite() {
            return Err(ConvertError::NotFinite {
                option,
                position: i + 1,
                field: (*field).to_owned(),
            });
        }
        *slot = value;
    }
    Ok(out)
}

/// Turn `imulab convert`'s input into `earth_from_body` and all its representations. Never
/// panics: any text gives a [`Converted`] or a [`ConvertError`].
pub fn convert_input(input: &ConvertInput) -> Result<Converted, ConvertError> {
    let rotation = |option| move |source| ConvertError::Rotation { option, source };
    let mut warnings = Vec::new();
    let q: UnitQuaternion<f64> = match input {
        ConvertInput::Quat(text) => {
            let wxyz = numbers::<4>("--quat", text)?;
            let (q, norm) = normalised_quat_from_wxyz(wxyz).map_err(rotation("--quat"))?;
            if (norm - 1.0).abs() > QUAT_NORM_WARNING {
                warnings.push(format!(
                    "the quaternion's norm is {norm}, not 1: it was normalised"
                ));
            }
            q
        }
        ConvertInput::Matrix(text) => {
            let m = numbers::<9>("--matrix", text)?;
            let rows = [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]];
            checked_quat_from_matrix(&rows, MATRIX_TOLERANCE).map_err(rotation("--matrix"))?
        }
        ConvertInput::Euler { text, extrinsic } => {
            let (sequence, angles) = text
                .split_once(':')
                .ok_or_else(|| ConvertError::EulerSyntax { text: text.clone() })?;
            let sequence: EulerSequence =
                sequence
                    .parse()
                    .map_err(|_| ConvertError::UnknownSequence {
                        sequence: sequence.to_owned(),
                    })?;
            let deg = numbers::<3>("--euler", angles)?;
            let kind = if *extrinsic {
                EulerKind::Extrinsic
            } else {
                EulerKind::Intrinsic
            };
            quat_from_euler(sequence, kind, deg.map(f64::to_radians))
        }
        ConvertInput::AxisAngle(text) => {
            let [x, y, z, deg] = numbers::<4>("--axis-angle", text)?;
            quat_from_axis_angle(Vector3::new(x, y, z), deg.to_radians())
                .map_err(rotation("--axis-angle"))?
        }
        ConvertInput::RotationVector(text) => {
            let [x, y, z] = numbers::<3>("--rotvec", text)?;
            quat_from_rotation_vector(Vector3::new(x, y, z)).map_err(rotation("--rotvec"))?
        }
    };
    Ok(Converted {
        representations: Representations::from_quat(&q),
        warnings,
    })
}
