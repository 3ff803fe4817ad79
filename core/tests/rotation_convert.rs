//! All representations at once (the `imulab convert` JSON), and the Learn-mode helpers.

use imulab_core::rotation::convert::{Representations, normalised_quat_from_wxyz};
use imulab_core::rotation::{
    EulerKind, EulerSequence, RotationError, angular_distance_rad, checked_quat_from_matrix,
    intermediate_frames, quat_from_euler, quat_from_rotation_vector, quat_from_ypr,
    rotation_axes_earth,
};
use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

#[test]
fn json_has_the_documented_layout() {
    let q = quat_from_ypr(30f64.to_radians(), 20f64.to_radians(), 10f64.to_radians());
    let r = Representations::from_quat(&q);
    let json = serde_json::to_value(&r).expect("serialisable");
    for key in [
        "quaternion_wxyz",
        "earth_from_body",
        "body_from_earth",
        "axis_angle",
        "rotation_vector_rad",
        "euler_deg",
        "gimbal_lock",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    let zyx = &json["euler_deg"]["intrinsic"]["ZYX"];
    let got: Vec<f64> = zyx
        .as_array()
        .expect("array")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    assert!(
        (got[0] - 30.0).abs() < 1e-12
            && (got[1] - 20.0).abs() < 1e-12
            && (got[2] - 10.0).abs() < 1e-12
    );
    // Extrinsic XYZ (roll, pitch, yaw) is the same rotation as intrinsic ZYX (yaw, pitch, roll).
    let xyz_ex: Vec<f64> = json["euler_deg"]["extrinsic"]["XYZ"]
        .as_array()
        .expect("array")
        .iter()
        .map(|v| v.as_f64().expect("number"))
        .collect();
    assert!((xyz_ex[0] - 10.0).abs() < 1e-12 && (xyz_ex[2] - 30.0).abs() < 1e-12);
    // Keys in the order of EulerSequence::ALL, 12 of each kind.
    let text = serde_json::to_string(&r).expect("serialisable");
    let intrinsic_at = text.find("\"intrinsic\":{").expect("intrinsic");
    let pos = |name: &str| {
        text[intrinsic_at..]
            .find(&format!("\"{name}\""))
            .expect("key")
    };
    assert!(pos("XYZ") < pos("ZYX") && pos("ZYX") < pos("XYX") && pos("XYX") < pos("ZYZ"));
    assert_eq!(
        json["gimbal_lock"]["extrinsic"]
            .as_object()
            .expect("object")
            .len(),
        12
    );
    // Every Euler triplet reproduces the rotation.
    for kind in [EulerKind::Intrinsic, EulerKind::Extrinsic] {
        for seq in EulerSequence::ALL {
            let deg = match kind {
                EulerKind::Intrinsic => r.euler_deg.intrinsic.get(seq),
                EulerKind::Extrinsic => r.euler_deg.extrinsic.get(seq),
            };
            let back = quat_from_euler(seq, kind, deg.map(f64::to_radians));
            assert!(angular_distance_rad(&back, &q) < 1e-12);
        }
    }
    // Matrices, axis-angle and rotation vector agree.
    assert!(
        angular_distance_rad(
            &checked_quat_from_matrix(&r.earth_from_body, 1e-9).expect("rotation"),
            &q
        ) < 1e-12
    );
    let rv = Vector3::from(r.rotation_vector_rad);
    assert!(angular_distance_rad(&quat_from_rotation_vector(rv).expect("finite"), &q) < 1e-12);
    assert!((rv.norm().to_degrees() - r.axis_angle.angle_deg).abs() < 1e-12);
    for i in 0..3 {
        for j in 0..3 {
            assert!((r.earth_from_body[i][j] - r.body_from_earth[j][i]).abs() < 1e-16);
        }
    }
}

#[test]
fn gimbal_lock_shows_in_the_flags() {
    let q = quat_from_ypr(0.3, FRAC_PI_2, 0.0);
    let r = Representations::from_quat(&q);
    assert!(r.gimbal_lock.intrinsic.get(EulerSequence::ZYX));
    assert!(r.gimbal_lock.extrinsic.get(EulerSequence::XYZ));
    assert!(!r.gimbal_lock.intrinsic.get(EulerSequence::ZXZ));
}

#[test]
fn quaternion_input_is_normalised_with_its_norm_reported() {
    let (q, norm) = normalised_quat_from_wxyz([2.0, 0.0, 0.0, 0.0]).expect("valid");
    assert!((norm - 2.0).abs() < 1e-15 && q.angle() < 1e-15);
    assert!(matches!(
        normalised_quat_from_wxyz([0.0; 4]),
        Err(RotationError::ZeroAxis { .. })
    ));
    assert!(matches!(
        normalised_quat_from_wxyz([f64::NAN, 0.0, 0.0, 1.0]),
        Err(RotationError::NotFinite { .. })
    ));
}

#[test]
fn intermediate_frames_and_gimbal_axes() {
    let angles = [0.4, -0.7, 1.2];
    for seq in EulerSequence::ALL {
        for kind in [EulerKind::Intrinsic, EulerKind::Extrinsic] {
            let frames = intermediate_frames(seq, kind, angles);
            assert!(angular_distance_rad(&frames[2], &quat_from_euler(seq, kind, angles)) < 1e-15);
            // After the first rotation only the first angle matters.
            assert!(
                angular_distance_rad(
                    &frames[0],
                    &quat_from_euler(seq, kind, [angles[0], 0.0, 0.0])
                ) < 1e-15
            );
            assert!(
                angular_distance_rad(
                    &frames[1],
                    &quat_from_euler(seq, kind, [angles[0], angles[1], 0.0])
                ) < 1e-15
            );
            let axes = rotation_axes_earth(seq, kind, angles);
            assert!(axes.iter().all(|a| (a.norm() - 1.0).abs() < 1e-15));
        }
    }
    // Gimbal lock, intrinsic ZYX at pitch 90°: the yaw axis (earth z) and the roll axis
    // (body x) line up, so yaw and roll turn about the same line.
    let axes = rotation_axes_earth(
        EulerSequence::ZYX,
        EulerKind::Intrinsic,
        [0.3, FRAC_PI_2, 0.5],
    );
    assert!(axes[0].cross(&axes[2]).norm() < 1e-15);
    let axes = rotation_axes_earth(EulerSequence::ZYX, EulerKind::Intrinsic, [0.3, 0.2, 0.5]);
    assert!(axes[0].cross(&axes[2]).norm() > 0.1);
}

#[test]
fn the_gimbal_axes_are_the_axes_each_rotation_turns_about() {
    // Intrinsic yaw 90°, pitch 30°, roll 45° in NED: yaw turns about down; pitch about the right
    // wing once the nose faces east, pointing south; roll about the nose, east and 30° up.
    let c30 = 30f64.to_radians().cos();
    let axes = rotation_axes_earth(
        EulerSequence::ZYX,
        EulerKind::Intrinsic,
        [FRAC_PI_2, 30f64.to_radians(), 45f64.to_radians()],
    );
    let want = [Vector3::z(), -Vector3::x(), Vector3::new(0.0, c30, -0.5)];
    for (got, want) in axes.iter().zip(want) {
        assert!((got - want).norm() < 1e-15, "{axes:?}");
    }
    // In every sequence: intrinsic, the third axis is the body's own (the full rotation of its
    // unit vector) and the second the once-turned one; extrinsic, the earth's axes.
    let angles = [0.4, -0.7, 1.2];
    let unit = |n: usize| Vector3::ith(n, 1.0);
    for seq in EulerSequence::ALL {
        let [i, j, k] = seq.axes();
        let axes = rotation_axes_earth(seq, EulerKind::Intrinsic, angles);
        let first = quat_from_euler(seq, EulerKind::Intrinsic, [angles[0], 0.0, 0.0]);
        let full = quat_from_euler(seq, EulerKind::Intrinsic, angles);
        let want = [unit(i), first * unit(j), full * unit(k)];
        for (got, want) in axes.iter().zip(want) {
            assert!((got - want).norm() < 1e-15, "{seq} intrinsic: {axes:?}");
        }
        let axes = rotation_axes_earth(seq, EulerKind::Extrinsic, angles);
        assert_eq!(axes, [unit(i), unit(j), unit(k)], "{seq} extrinsic");
    }
}

#[test]
fn euler_interpolation_is_not_slerp() {
    use imulab_core::rotation::{lerp_euler, slerp};
    let (seq, kind) = (EulerSequence::ZYX, EulerKind::Intrinsic);
    let (from, to) = ([0.0, 0.0, 0.0], [FRAC_PI_2, 1.2, FRAC_PI_2]);
    let (a, b) = (
        quat_from_euler(seq, kind, from),
        quat_from_euler(seq, kind, to),
    );
    let total = angular_distance_rad(&a, &b);
    let mut worst_rate_deviation = 0.0_f64;
    for k in 1..10 {
        let t = f64::from(k) / 10.0;
        let e = lerp_euler(seq, kind, from, to, t);
        let s = slerp(&a, &b, t);
        // Slerp moves at a constant rate; Euler interpolation does not.
        assert!((angular_distance_rad(&a, &s) - t * total).abs() < 1e-12);
        worst_rate_deviation =
            worst_rate_deviation.max((angular_distance_rad(&a, &e) - t * total).abs());
    }
    assert!(angular_distance_rad(&lerp_euler(seq, kind, from, to, 1.0), &b) < 1e-15);
    // Each angle goes linearly from its start: a quarter of the way from (0.3, −0.2, 0.5) to
    // (1.1, 0.6, −0.3) is (0.5, 0, 0.3).
    let quarter = lerp_euler(seq, kind, [0.3, -0.2, 0.5], [1.1, 0.6, -0.3], 0.25);
    let want = quat_from_euler(seq, kind, [0.5, 0.0, 0.3]);
    assert!(angular_distance_rad(&quarter, &want) < 1e-15);
    println!(
        "Euler lerp deviates from constant rate by up to {:.2}°",
        worst_rate_deviation.to_degrees()
    );
    assert!(worst_rate_deviation > 1f64.to_radians());
}

#[test]
fn convert_input_reads_every_option_and_names_the_bad_field() {
    use imulab_core::rotation::convert::{ConvertError, ConvertInput, convert_input};
    let quat_of = |input: ConvertInput| {
        let r = convert_input(&input).expect("valid input").representations;
        r.quaternion_wxyz
    };
    // 90° about z, every way it can be typed.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let want = [s, 0.0, 0.0, s];
    for input in [
        ConvertInput::Quat("0.7071067811865476, 0, 0, 0.7071067811865476".into()),
        ConvertInput::Matrix("0,-1,0, 1,0,0, 0,0,1".into()),
        ConvertInput::Euler {
            text: "ZYX:90,0,0".into(),
            extrinsic: false,
        },
        ConvertInput::AxisAngle("0,0,2,90".into()),
        ConvertInput::RotationVector(format!("0,0,{FRAC_PI_2}")),
    ] {
        let got = quat_of(input.clone());
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-12, "{input:?}: {got:?}");
        }
    }
    // The position named in an error is the field's, 1-based.
    assert_eq!(
        convert_input(&ConvertInput::Quat("1, 0, x, 0".into())).unwrap_err(),
        ConvertError::NotANumber {
            option: "--quat",
            position: 3,
            field: "x".into(),
        }
    );
    assert_eq!(
        convert_input(&ConvertInput::RotationVector("0, inf, 0".into())).unwrap_err(),
        ConvertError::NotFinite {
            option: "--rotvec",
            position: 2,
            field: "inf".into(),
        }
    );
}

#[test]
fn a_quaternion_typed_off_unit_is_normalised_and_the_user_told_its_norm() {
    use imulab_core::rotation::convert::{ConvertInput, convert_input};
    let max_abs_diff = |a: [f64; 4], b: [f64; 4]| {
        a.iter()
            .zip(b)
            .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
    };
    // A half turn about z typed with norm 3 is the unit quaternion (0, 0, 0, 1).
    let (q, norm) = normalised_quat_from_wxyz([0.0, 0.0, 0.0, 3.0]).expect("valid");
    assert!(max_abs_diff([q.w, q.i, q.j, q.k], [0.0, 0.0, 0.0, 1.0]) < 1e-15);
    assert!((norm - 3.0).abs() < 1e-15);
    let c = convert_input(&ConvertInput::Quat("0, 0, 0, 3".into())).expect("valid");
    let wxyz = c.representations.quaternion_wxyz;
    assert!(max_abs_diff(wxyz, [0.0, 0.0, 0.0, 1.0]) < 1e-15, "{wxyz:?}");
    assert_eq!(
        c.warnings,
        ["the quaternion's norm is 3, not 1: it was normalised"]
    );
    // A unit quaternion, and one within the warning's 1e-6 of unit, are taken without a word.
    for text in ["0.5, 0.5, 0.5, 0.5", "0.5000001, 0.5, 0.5, 0.5"] {
        let c = convert_input(&ConvertInput::Quat(text.into())).expect("valid");
        assert!(c.warnings.is_empty(), "{text}: {:?}", c.warnings);
    }
}
