//! `imulab convert`'s input parsing (core's `rotation::convert::convert_input`).

use imulab_core::rotation::EulerSequence;
use imulab_core::rotation::convert::{
    self as core_convert, ConvertInput, Converted, Representations,
};

use crate::Input;

/// Number texts for the structured mode.
const NUMBER_TEXTS: [&str; 14] = [
    "nan", "inf", "-inf", "1e308", "-1e400", "0", "-0", " 1 ", "", "1e-320", "+1", "0x1", "1_0",
    "1.",
];

fn finite_unit(input: &ConvertInput, r: &Representations) {
    let q = r.quaternion_wxyz;
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(
        q.iter().all(|v| v.is_finite()) && (norm - 1.0).abs() < 1e-9 && q[0] >= 0.0,
        "{input:?}: quaternion {q:?} is not finite, unit and canonical"
    );
    let m = r.earth_from_body;
    for (i, row) in m.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let col_dot: f64 = (0..3).map(|k| m[k][i] * m[k][j]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                v.is_finite() && (col_dot - want).abs() < 1e-9,
                "{input:?}: matrix {m:?} is not a rotation"
            );
            assert!((r.body_from_earth[j][i] - v).abs() < 1e-15, "transpose");
        }
    }
    assert!(
        r.axis_angle.axis.iter().all(|v| v.is_finite())
            && (0.0..=180.0 + 1e-9).contains(&r.axis_angle.angle_deg),
        "{input:?}: axis-angle {:?}",
        r.axis_angle
    );
    assert!(r.rotation_vector_rad.iter().all(|v| v.is_finite()));
    for s in EulerSequence::ALL {
        for e in [r.euler_deg.intrinsic.get(s), r.euler_deg.extrinsic.get(s)] {
            assert!(
                e.iter().all(|v| v.is_finite()),
                "{input:?}: {s:?} Euler angles {e:?}"
            );
        }
    }
}

fn number_text(input: &mut Input<'_>) -> String {
    match input.byte() % 4 {
        0 => NUMBER_TEXTS[input.choice(NUMBER_TEXTS.len())].to_owned(),
        1 => format!("{:e}", input.f64()),
        _ => format!("{}", input.f64()),
    }
}

/// `convert_input`: any text after any option gives every representation — finite, a unit
/// canonical quaternion, an orthonormal matrix and its transpose, an angle in [0°, 180°] —
/// or a one-line error; and the printed quaternion fed back as `--quat` gives the same
/// rotation. The first byte picks the option and whether the text is raw bytes or numbers
/// (odd texts among them) joined by commas.
pub fn convert_input(data: &[u8]) {
    let mut input = Input::new(data);
    let head = input.byte();
    let text = if head & 0x80 == 0 {
        String::from_utf8_lossy(input.rest()).into_owned()
    } else {
        let n = [3, 4, 9][input.choice(3)] + usize::from(input.byte().is_multiple_of(8));
        let mut fields: Vec<String> = (0..n).map(|_| number_text(&mut input)).collect();
        if head & 0x40 != 0 {
            let names = EulerSequence::ALL.map(EulerSequence::name);
            let seq = names[input.choice(names.len())];
            fields[0] = format!("{seq}:{}", fields[0]);
        }
        fields.join(",")
    };
    let extrinsic = head & 0x20 != 0;
    let parsed = match head % 5 {
        0 => ConvertInput::Quat(text),
        1 => ConvertInput::Matrix(text),
        2 => ConvertInput::Euler { text, extrinsic },
        3 => ConvertInput::AxisAngle(text),
        _ => ConvertInput::RotationVector(text),
    };
    match core_convert::convert_input(&parsed) {
        Ok(Converted {
            representations,
            warnings,
        }) => {
            finite_unit(&parsed, &representations);
            assert!(warnings.iter().all(|w| !w.contains('\n')), "{warnings:?}");
            let q = representations.quaternion_wxyz;
            let again = core_convert::convert_input(&ConvertInput::Quat(format!(
                "{},{},{},{}",
                q[0], q[1], q[2], q[3]
            )))
            .unwrap_or_else(|e| panic!("the printed quaternion {q:?} is refused: {e}"));
            let p = again.representations.quaternion_wxyz;
            let dot: f64 = p.iter().zip(&q).map(|(a, b)| a * b).sum();
            assert!(dot.abs() > 1.0 - 1e-12, "round trip {q:?} → {p:?}");
        }
        Err(e) => {
            let message = e.to_string();
            assert!(
                !message.is_empty() && !message.contains('\n'),
                "error message {message:?}"
            );
        }
    }
}
