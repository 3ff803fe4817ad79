//! `imulab convert`: one orientation in, every representation out (JSON), as core's
//! [`Representations`] defines them. Degrees at this edge only; core works in radians.

use imulab_core::rotation::convert::{Representations, normalised_quat_from_wxyz};
use imulab_core::rotation::{
    EulerKind, EulerSequence, checked_quat_from_matrix, quat_from_axis_angle, quat_from_euler,
    quat_from_rotation_vector,
};
use nalgebra::{UnitQuaternion, Vector3};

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

/// The result: the rotation's representations and warnings for stderr.
#[derive(Clone, Debug)]
pub struct Converted {
    /// Every representation of the rotation.
    pub representations: Representations,
    /// Things the user should know (a quaternion that was not unit, …).
    pub warnings: Vec<String>,
}

/// Parse `n` comma-separated finite numbers for option `option`.
fn numbers<const N: usize>(option: &str, text: &str) -> Result<[f64; N], String> {
    let fields: Vec<&str> = text.split(',').map(str::trim).collect();
    if fields.len() != N {
        return Err(format!(
            "{option} takes {N} comma-separated numbers, got {} in {text:?}",
            fields.len()
        ));
    }
    let mut out = [0.0; N];
    for (i, (slot, field)) in out.iter_mut().zip(&fields).enumerate() {
        let value: f64 = field
            .parse()
            .map_err(|_| format!("{option}: value {} ({field:?}) is not a number", i + 1))?;
        if !value.is_finite() {
            return Err(format!("{option}: value {} ({field}) is not finite", i + 1));
        }
        *slot = value;
    }
    Ok(out)
}

/// Turn the input into `earth_from_body` and all its representations.
pub fn convert(input: &ConvertInput) -> Result<Converted, String> {
    let mut warnings = Vec::new();
    let q: UnitQuaternion<f64> = match input {
        ConvertInput::Quat(text) => {
            let wxyz = numbers::<4>("--quat", text)?;
            let (q, norm) = normalised_quat_from_wxyz(wxyz).map_err(|e| format!("--quat: {e}"))?;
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
            checked_quat_from_matrix(&rows, MATRIX_TOLERANCE)
                .map_err(|e| format!("--matrix: {e}"))?
        }
        ConvertInput::Euler { text, extrinsic } => {
            let (sequence, angles) = text.split_once(':').ok_or_else(|| {
                format!("--euler takes SEQ:A1,A2,A3 (e.g. ZYX:30,10,5), got {text:?}")
            })?;
            let sequence: EulerSequence = sequence.parse().map_err(|_| {
                format!(
                    "--euler: unknown sequence {sequence:?}; use one of {}",
                    EulerSequence::ALL.map(EulerSequence::name).join(", ")
                )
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
                .map_err(|e| format!("--axis-angle: {e}"))?
        }
        ConvertInput::RotationVector(text) => {
            let [x, y, z] = numbers::<3>("--rotvec", text)?;
            quat_from_rotation_vector(Vector3::new(x, y, z))
                .map_err(|e| format!("--rotvec: {e}"))?
        }
    };
    Ok(Converted {
        representations: Representations::from_quat(&q),
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reps(input: &ConvertInput) -> Representations {
        convert(input).expect("converts").representations
    }

    #[test]
    fn intrinsic_zyx_is_yaw_pitch_roll_and_extrinsic_reverses_the_order() {
        // Intrinsic ZYX (a, b, c) = Rz(a)·Ry(b)·Rx(c); extrinsic ZYX (a, b, c) = Rx(c)·Ry(b)·Rz(a),
        // which equals intrinsic XYZ (c, b, a).
        let r = reps(&ConvertInput::Euler {
            text: "ZYX:30,20,10".into(),
            extrinsic: false,
        });
        let zyx = r.euler_deg.intrinsic.get(EulerSequence::ZYX);
        for (got, want) in zyx.iter().zip([30.0, 20.0, 10.0]) {
            assert!((got - want).abs() < 1e-9, "{zyx:?}");
        }
        let e = reps(&ConvertInput::Euler {
            text: "ZYX:30,20,10".into(),
            extrinsic: true,
        });
        let xyz = e.euler_deg.intrinsic.get(EulerSequence::XYZ);
        for (got, want) in xyz.iter().zip([10.0, 20.0, 30.0]) {
            assert!((got - want).abs() < 1e-9, "{xyz:?}");
        }
    }

    #[test]
    fn axis_angle_about_z_matches_the_published_quaternion() {
        // q = cos(α/2) + k·sin(α/2) for 90° about z.
        let r = reps(&ConvertInput::AxisAngle("0,0,2,90".into()));
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for (got, want) in r.quaternion_wxyz.iter().zip([h, 0.0, 0.0, h]) {
            assert!((got - want).abs() < 1e-12);
        }
        // earth_from_body maps body x to earth y.
        assert!((r.earth_from_body[1][0] - 1.0).abs() < 1e-12);
        assert!((r.body_from_earth[0][1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_non_unit_quaternion_is_normalised_with_a_warning() {
        let c = convert(&ConvertInput::Quat("2,0,0,0".into())).expect("converts");
        for (got, want) in c
            .representations
            .quaternion_wxyz
            .iter()
            .zip([1.0, 0.0, 0.0, 0.0])
        {
            assert!((got - want).abs() < 1e-15);
        }
        assert_eq!(c.warnings.len(), 1);
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        for input in [
            ConvertInput::Quat("1,0,0".into()),
            ConvertInput::Quat("1,0,0,x".into()),
            ConvertInput::Quat("0,0,0,0".into()),
            ConvertInput::Quat("NaN,0,0,0".into()),
            ConvertInput::Matrix("1,0,0,0,1,0,0,0,2".into()),
            ConvertInput::Matrix("1,0,0,0,1,0,0,0,-1".into()),
            ConvertInput::Euler {
                text: "ZZX:1,2,3".into(),
                extrinsic: false,
            },
            ConvertInput::Euler {
                text: "ZYX 1,2,3".into(),
                extrinsic: false,
            },
            ConvertInput::AxisAngle("0,0,0,90".into()),
            ConvertInput::RotationVector("inf,0,0".into()),
        ] {
            let e = convert(&input).expect_err("rejected");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
