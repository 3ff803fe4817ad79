//! `imulab convert`: one orientation in, every representation out (JSON), as core's
//! [`Representations`](imulab_core::rotation::convert::Representations) defines them. The
//! parsing of the input text lives in core (`rotation::convert::convert_input`, fuzzed there);
//! this is the CLI's thin wrapper. Degrees at this edge only; core works in radians.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

pub use imulab_core::rotation::convert::{
    ConvertInput, Converted, MATRIX_TOLERANCE, QUAT_NORM_WARNING,
};

#[cfg(test)]
use imulab_core::rotation::{EulerSequence, convert::Representations};

/// Turn the input into `earth_from_body` and all its representations; the error is the
/// one-line message the CLI prints.
pub fn convert(input: &ConvertInput) -> Result<Converted, String> {
    imulab_core::rotation::convert::convert_input(input).map_err(|e| e.to_string())
}

/// `imulab convert`: the representations as one JSON line on stdout, warnings on stderr.
pub fn run(input: &ConvertInput) -> Result<(), String> {
    let converted = convert(input)?;
    for warning in &converted.warnings {
        eprintln!("imulab: warning: {warning}");
    }
    let json = serde_json::to_string(&converted.representations).map_err(|e| e.to_string())?;
    println!("{json}");
    Ok(())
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
