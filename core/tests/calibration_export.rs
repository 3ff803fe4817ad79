//! Every export format read back by `import` (values within the printed precision, each
//! format's convention mapped to `m_cal = soft_iron · (m_raw − hard_iron)`), the `MotionCal`
//! packet's extras, and `import` never panicking on any bytes.

use imulab_core::calibration::export::{
    ExportError, ExportExtras, ExportFormat, export, export_with, import,
};
use imulab_core::calibration::packet::decode_motioncal_packet;
use imulab_core::calibration::{CalibrateOptions, CalibrationReport, FitModel, calibrate};
use imulab_core::sim::Prng;
use nalgebra::{Matrix3, Vector3};

/// A report from points on a known ellipsoid (hard iron h, soft iron S, |B| 47), in µT or counts.
fn report(units_are_ut: bool, scale: f64) -> CalibrationReport {
    let h = Vector3::new(12.25, -30.5, 7.75) * scale;
    let s = Matrix3::new(1.08, 0.05, -0.02, 0.05, 0.94, 0.03, -0.02, 0.03, 1.01);
    let s_inv = s.try_inverse().expect("invertible");
    let mut rng = Prng::new(3);
    let pts: Vec<Vector3<f64>> = (0..800)
        .map(|_| {
            let d = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
            s_inv * d * (47.0 * scale)
                + h
                + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * (0.1 * scale)
        })
        .collect();
    calibrate(
        &pts,
        None,
        &CalibrateOptions {
            units_are_ut,
            ..CalibrateOptions::default()
        },
    )
    .expect("calibrates")
}

#[test]
fn every_format_round_trips_in_its_own_convention() {
    for (units_are_ut, scale, units) in [(true, 1.0, "uT"), (false, 300.0, "counts")] {
        let r = report(units_are_ut, scale);
        let c = &r.calibration;
        for format in ExportFormat::ALL {
            let bytes = export(&r, format).expect("a finite calibration exports");
            assert_eq!(format.is_binary(), format == ExportFormat::MotionCal);
            let back = import(format, &bytes).unwrap_or_else(|e| panic!("{format}: {e}"));
            let (tol_h, tol_s) = match format {
                ExportFormat::Json | ExportFormat::Matlab => (0.0, 0.0),
                ExportFormat::CHeader | ExportFormat::Fusion | ExportFormat::MotionCal => {
                    (1e-7 * c.hard_iron.amax(), 1e-7)
                }
                ExportFormat::Magneto => (0.5e-4, 0.5e-6),
            };
            let dh = (back.hard_iron - c.hard_iron).amax();
            let ds = (back.soft_iron - c.soft_iron).amax();
            assert!(dh <= tol_h + 1e-12, "{format} {units}: hard iron {dh}");
            assert!(ds <= tol_s + 1e-12, "{format} {units}: soft iron {ds}");
            let f = back.field_strength.expect("field strength carried");
            assert!((f - c.field_strength).abs() <= tol_h.max(1e-7 * c.field_strength) + 1e-12);
            if format == ExportFormat::Json {
                assert_eq!(back.units.as_deref(), Some(units));
                assert_eq!(back.model.as_deref(), Some(c.model.as_str()));
            }
            if !format.is_binary() {
                let text = String::from_utf8(bytes).expect("UTF-8");
                assert!(
                    text.contains(units) || format == ExportFormat::Json,
                    "{format}: units not stated"
                );
            }
        }
        // MATLAB's A multiplies row vectors from the right: (m − b)·A = (S·(m − h))ᵀ.
        let text =
            String::from_utf8(export(&r, ExportFormat::Matlab).expect("exports")).expect("UTF-8");
        let a_line = text
            .lines()
            .find(|l| l.starts_with("A = ["))
            .expect("A line");
        let nums: Vec<f64> = a_line
            .trim_start_matches("A = [")
            .trim_end_matches("];")
            .split([' ', ';'])
            .filter_map(|t| t.parse().ok())
            .collect();
        let a = Matrix3::from_row_slice(&nums);
        let b = c.hard_iron;
        for m in [
            Vector3::new(40.0, 2.0, -9.0) * scale,
            Vector3::new(-3.0, 50.0, 20.0) * scale,
        ] {
            let row = (m - b).transpose() * a;
            let want = c.apply(&m);
            assert!((row.transpose() - want).amax() < 1e-12 * scale.max(1.0) * 100.0);
        }
    }
}

#[test]
fn the_motioncal_packet_carries_the_given_offsets() {
    let r = report(true, 1.0);
    let extras = ExportExtras {
        accel_offset_m_s2: Vector3::new(0.125, -0.25, 0.5),
        gyro_offset_rad_s: Vector3::new(0.01, -0.02, 0.03),
    };
    let bytes = export_with(&r, ExportFormat::MotionCal, &extras).expect("within f32");
    let p = decode_motioncal_packet(&bytes).expect("valid packet");
    // 0.125, −0.25 and 0.5 are exact in f32.
    for (got, want) in p.accel_offset_m_s2.iter().zip([0.125, -0.25, 0.5]) {
        assert!((got - want).abs() < f32::EPSILON);
    }
    assert!((f64::from(p.gyro_offset_rad_s[2]) - 0.03).abs() < 1e-8);
    let plain = decode_motioncal_packet(&export(&r, ExportFormat::MotionCal).expect("within f32"))
        .expect("valid");
    assert!(plain.accel_offset_m_s2.iter().all(|v| *v == 0.0));
    // The packet's field strength is |m_cal|: soft iron of determinant 1 with the fitted B.
    assert!((f64::from(p.field_strength_ut) - r.calibration.field_strength).abs() < 1e-4);
}

#[test]
fn import_never_panics_on_any_bytes() {
    let r = report(true, 1.0);
    let mut rng = Prng::new(9);
    for format in ExportFormat::ALL {
        let good = export(&r, format).expect("exports");
        // Every truncation.
        for n in 0..good.len() {
            let _ = import(format, &good[..n]);
        }
        // Random byte changes and random bytes.
        for _ in 0..300 {
            let mut bad = good.clone();
            let k = (rng.uniform_in(0.0, 1.0) * bad.len() as f64) as usize % bad.len();
            bad[k] = (rng.uniform_in(0.0, 256.0) as u32 % 256) as u8;
            let _ = import(format, &bad);
            let noise: Vec<u8> = (0..(rng.uniform_in(0.0, 200.0) as usize))
                .map(|_| (rng.uniform_in(0.0, 256.0) as u32 % 256) as u8)
                .collect();
            assert!(import(format, &noise).is_err() || format != ExportFormat::MotionCal);
        }
        // Other formats' bytes are an error, not a panic.
        for other in ExportFormat::ALL {
            if other != format {
                assert!(
                    import(format, &export(&r, other).expect("exports")).is_err(),
                    "{format} accepted {other}"
                );
            }
        }
    }
    for junk in [
        &b""[..],
        b"{",
        b"[]",
        b"{\"hard_iron\":[1,2]}",
        b"\xff\xfe",
        b"A = [1 2 3];",
    ] {
        for format in ExportFormat::ALL {
            assert!(import(format, junk).is_err(), "{format}: {junk:?}");
        }
    }
}

#[test]
fn a_calibration_beyond_f32_has_no_motioncal_packet_but_its_text_exports() {
    // (field, row-major index into hard iron (0..3), field strength (3), soft iron (4..13)).
    for (field, at, value) in [
        ("hard_iron[0]", 0, 1e39),
        ("field_strength", 3, f64::INFINITY),
        ("soft_iron[1][2]", 4 + 5, -1e300),
        ("soft_iron[2][0]", 4 + 6, f64::NAN),
    ] {
        let mut r = report(true, 1.0);
        let c = &mut r.calibration;
        match at {
            0..3 => c.hard_iron[at] = value,
            3 => c.field_strength = value,
            _ => c.soft_iron[((at - 4) / 3, (at - 4) % 3)] = value,
        }
        let e = export(&r, ExportFormat::MotionCal).expect_err("beyond f32");
        assert!(
            matches!(&e, ExportError::NotRepresentable { field: f, .. } if f == field),
            "{field}: {e}"
        );
        assert!(e.to_string().starts_with(field), "{e}");
        // The text formats carry any f64 (JSON writes a non-finite value as null).
        for format in ExportFormat::ALL
            .into_iter()
            .filter(|f| *f != ExportFormat::MotionCal)
        {
            assert!(export(&r, format).is_ok_and(|b| !b.is_empty()), "{format}");
        }
    }
    // f32::MAX itself is carried.
    let mut r = report(true, 1.0);
    r.calibration.hard_iron.y = f64::from(f32::MAX);
    assert!(export(&r, ExportFormat::MotionCal).is_ok());
}

#[test]
fn models_are_named_as_the_cli_and_the_json_spell_them() {
    // The names `imulab calibrate --model` takes and the JSON's "model" key holds (written out
    // here, not taken from the code): a blank or misspelt name would not read back as the model.
    let names = [
        (FitModel::Four, "4"),
        (FitModel::Seven, "7"),
        (FitModel::Ten, "10"),
        (FitModel::Ellipsoid, "ellipsoid"),
        (FitModel::Joint, "joint"),
    ];
    for (model, name) in names {
        assert_eq!(model.as_str(), name, "{model:?}");
    }
    let r = report(true, 1.0);
    let bytes = export(&r, ExportFormat::Json).expect("exports");
    let doc: serde_json::Value = serde_json::from_slice(&bytes).expect("the export is JSON");
    let expected = names
        .iter()
        .find(|(m, _)| *m == r.calibration.model)
        .map(|(_, n)| *n)
        .expect("a named model");
    assert_eq!(doc["model"], expected);
}
