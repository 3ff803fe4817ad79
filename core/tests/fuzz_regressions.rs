//! The bugs the cargo-fuzz targets found (core/fuzz, RELIABILITY.md "Fuzzing"), each as a
//! plain test of the fixed behaviour. The crashing inputs themselves are replayed by
//! `core/fuzz_checks/tests/replay.rs` from `core/fuzz/regressions/<target>/`.

use imulab_core::calibration::export::{ExportError, ExportFormat, import};
use imulab_core::calibration::packet::{MotionCalPacket, encode_motioncal_packet};
use imulab_core::calibration::{
    CalibError, MagCalibration, RobustLoss, RobustOptions, fit_four, refine,
};
use imulab_core::filter::build_filter;
use imulab_core::rotation::convert::{ConvertInput, convert_input};
use imulab_core::rotation::{quat_exp, quat_from_axis_angle, quat_from_rotation_vector};
use nalgebra::{UnitQuaternion, Vector3};

fn assert_finite_unit(q: &UnitQuaternion<f64>, what: &str) {
    let c = q.quaternion().coords;
    assert!(
        c.iter().all(|v| v.is_finite()) && (c.norm() - 1.0).abs() < 1e-12,
        "{what}: {c:?}"
    );
}

/// Points on a sphere of radius 50 about (10, −20, 5) (a Fibonacci lattice).
fn sphere(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = i as f64 * 2.399_963_229_728_653;
            Vector3::new(10.0, -20.0, 5.0) + 50.0 * Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

#[test]
fn huge_rotation_vectors_and_axes_give_unit_quaternions() {
    // `imulab convert --rotvec 1,1e308,50` gave NaN: |v|² overflowed.
    let q = quat_from_rotation_vector(Vector3::new(1.0, 1e308, 50.0)).expect("finite input");
    assert_finite_unit(&q, "rotvec 1e308");
    // The vector is y to within 1e-306: the rotation's axis is ±y (whatever the angle).
    let im = q.imag();
    if im.norm() > 1e-9 {
        assert!((im.y.abs() / im.norm() - 1.0).abs() < 1e-12, "{im:?}");
    }
    let c = convert_input(&ConvertInput::RotationVector("+1,1e308,50".into())).expect("converts");
    let w = c.representations.quaternion_wxyz;
    assert!(w.iter().all(|v| v.is_finite()), "{w:?}");

    // quat_exp of a pure quaternion beyond 1.3e154: the axis is kept.
    let e = quat_exp(Vector3::new(1e200, 0.0, 0.0));
    assert_finite_unit(&e, "quat_exp 1e200");
    assert!(e.j.abs() < 1e-300 && e.k.abs() < 1e-300);

    // An axis of 1e308 components is the same axis as (1, 1, 0): it was normalised to zero.
    let big = quat_from_axis_angle(Vector3::new(1e308, 1e308, 0.0), 1.0).expect("finite");
    let small = quat_from_axis_angle(Vector3::new(1.0, 1.0, 0.0), 1.0).expect("finite");
    assert!(big.angle_to(&small) < 1e-12, "{big:?} vs {small:?}");
}

#[test]
fn a_motioncal_packet_with_infinities_is_not_imported() {
    // A calibration beyond f32's range exported as infinity (export refuses it now:
    // `calibration_export.rs`); a packet holding one must not import.
    let packet = MotionCalPacket {
        mag_hard_iron_ut: [f32::NEG_INFINITY, 0.0, 0.0],
        ..MotionCalPacket::default()
    };
    let bytes = encode_motioncal_packet(&packet);
    let e = import(ExportFormat::MotionCal, &bytes).expect_err("non-finite refused");
    assert!(matches!(e, ExportError::Malformed { .. }), "{e}");
    // The default packet still imports.
    let ok = import(
        ExportFormat::MotionCal,
        &encode_motioncal_packet(&MotionCalPacket::default()),
    )
    .expect("default packet");
    assert_eq!(ok.field_strength, Some(50.0));
}

#[test]
fn refine_refuses_bad_loss_thresholds_and_never_returns_a_nan_fit_error() {
    let points = sphere(200);
    let initial = fit_four(&points).expect("sphere fits");
    for loss in [
        RobustLoss::Huber { k: -1.4e30 },
        RobustLoss::Huber { k: 0.0 },
        RobustLoss::Tukey { c: f64::NAN },
        RobustLoss::Tukey { c: f64::INFINITY },
    ] {
        let opts = RobustOptions {
            loss,
            ..RobustOptions::default()
        };
        let e = refine(&points, &initial, &opts).expect_err("bad threshold");
        assert!(
            matches!(e, CalibError::InvalidOption { .. }),
            "{loss:?}: {e}"
        );
    }
    // One reading at 1e200 among the sphere: Tukey weighs it 0 and 0·∞ made the fit error NaN.
    let mut spoilt = points.clone();
    spoilt[7] = Vector3::new(1e200, 0.0, 0.0);
    let opts = RobustOptions {
        loss: RobustLoss::Tukey { c: 4.685 },
        ..RobustOptions::default()
    };
    match refine(&spoilt, &initial, &opts) {
        Ok(fit) => {
            let c = &fit.calibration;
            assert!(c.fit_error_percent.is_finite(), "{c:?}");
            assert!(
                (c.hard_iron - Vector3::new(10.0, -20.0, 5.0)).norm() < 1e-6,
                "{c:?}"
            );
        }
        Err(e) => assert!(matches!(e, CalibError::Numerical { .. }), "{e}"),
    }
}

#[test]
fn a_known_field_strength_out_of_range_is_refused() {
    let cal = fit_four(&sphere(100)).expect("sphere fits");
    // 5e-324 µT scaled the soft iron to exactly zero.
    for field in [5e-324, 1e-310] {
        let e = cal.with_field_strength(field).expect_err("tiny field");
        assert!(
            matches!(e, CalibError::InvalidOption { .. }),
            "{field}: {e}"
        );
    }
    let e = MagCalibration {
        raw_field_strength: 1e-300,
        ..cal.clone()
    }
    .with_field_strength(1e300)
    .expect_err("overflowing scale");
    assert!(matches!(e, CalibError::InvalidOption { .. }), "{e}");
    let ok = cal.with_field_strength(50.0).expect("ordinary field");
    assert!((ok.apply(&Vector3::new(60.0, -20.0, 5.0)).norm() - 50.0).abs() < 1e-9);
}

#[test]
fn filters_stay_unit_with_gyro_and_readings_beyond_1e154() {
    for name in ["imulab", "eskf", "gyro", "mahony", "madgwick"] {
        for use_mag in [false, true] {
            let mut f = build_filter(name, use_mag).expect("builds");
            let (a, m) = (Vector3::new(0.1, 0.2, -9.8), Vector3::new(20.0, 1.0, 40.0));
            f.update(0.0, Vector3::zeros(), Some(a), Some(m));
            // A gyro of 5e219 rad/s: |ω·dt|² overflowed inside the exponential map (NaN).
            f.update(0.01, Vector3::new(-5e219, -5e219, 3e-291), Some(a), None);
            assert_finite_unit(&f.earth_from_body(), &format!("{name} huge gyro"));
            // A magnetometer of 1e200 µT: its norm overflowed the field reference (NaN).
            f.update(
                0.01,
                Vector3::zeros(),
                Some(a),
                Some(Vector3::new(1e200, 0.0, 1e200)),
            );
            f.update(
                0.01,
                Vector3::zeros(),
                Some(Vector3::new(1e200, 0.0, 0.0)),
                Some(m),
            );
            for _ in 0..50 {
                f.update(0.01, Vector3::new(0.01, 0.0, 0.0), Some(a), Some(m));
            }
            assert_finite_unit(&f.earth_from_body(), &format!("{name} huge readings"));
            let internals = f.internals();
            assert!(
                internals.scalars.iter().all(|(_, v)| !v.is_nan()),
                "{name}: {internals:?}"
            );
        }
    }
}

/// Found when the fuzz checks met the malformed-input work: a line over the length limit before
/// any data is judged by its first `max_line_bytes` bytes (binary, or a line too long), and that
/// judgement must not depend on where the input's chunks were cut (it took only the part before
/// the last cut when the newline came in a later chunk).
#[test]
fn an_overlong_first_line_is_judged_alike_in_any_chunking() {
    use imulab_core::formats::{ParseOptions, StreamParser, parse_bytes};
    let options = ParseOptions {
        max_line_bytes: 64,
        ..ParseOptions::default()
    };
    // Ten text bytes, then binary ones, then a newline: 130 bytes on line 1.
    let mut bytes = b"Time,ax,ay".to_vec();
    bytes.extend((0..120_u8).map(|i| i.wrapping_mul(37) | 0x80));
    bytes.push(b'\n');
    let whole = format!("{:?}", parse_bytes(&bytes, &options).err());
    for cut in [1, 10, 40, 63, 64, 65, 100, 130] {
        let mut p = StreamParser::new(options.clone());
        let (a, b) = bytes.split_at(cut);
        p.feed(a);
        p.feed(b);
        let chunked = format!("{:?}", p.into_recording().err());
        assert_eq!(chunked, whole, "cut at {cut}");
    }
}

#[test]
fn a_corrupt_gzip_keeps_the_text_before_the_damage_in_any_chunking() {
    // Fed whole, the decoder's error came before its buffered output reached the parser: a
    // short corrupt file gave "corrupt deflate stream" and nothing, fed in small pieces the
    // same bytes gave the text before the damage (found by `stream_chunks`).
    use std::io::Write as _;

    use imulab_core::formats::{ParseOptions, Recording, StreamParser, parse_bytes};
    // Text, binary bytes on line 1 (the body of the fuzzer's input), and a text file.
    let bodies: [&[u8]; 2] = [
        b"ati\xff\xff\xff\x00\x00\x00\x80Hello\nRaw:105,?0.02",
        b"Time (s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)\n\
          0.00,0.0100,-0.0200,1.0000\n0.01,0.0110,-0.0190,0.9990\n",
    ];
    for body in bodies {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(body).expect("in memory");
        let gz = enc.finish().expect("in memory");
        let options = ParseOptions::default();
        let describe = |r: Result<Recording, _>| {
            format!("{:?}", r.map(|rec| (rec.samples.len(), rec.warnings)))
        };
        // Every byte of the deflate data (after the 10-byte header, before the 8-byte trailer).
        for at in 10..gz.len() - 8 {
            let mut bytes = gz.clone();
            bytes[at] ^= 0x5a;
            let whole = describe(parse_bytes(&bytes, &options));
            for chunk in [1, 3, 16] {
                let mut p = StreamParser::new(options.clone());
                for piece in bytes.chunks(chunk) {
                    p.feed(piece);
                }
                assert_eq!(
                    describe(p.into_recording()),
                    whole,
                    "corrupt at {at}, chunks of {chunk}"
                );
            }
        }
    }
}

#[test]
fn the_ecompass_inclination_stays_finite_when_its_low_pass_cancels_to_zero() {
    // With dt = τ the low-pass weight is exactly ½: a reading (1, 0, 0) m/s² and then
    // (−1, 0, 0) leave the filtered accelerometer at exactly zero; normalising it gave a NaN
    // inclination (found by `filters`). No direction now means no update.
    use imulab_core::filter::{ECompass, ECompassParams, OrientationFilter};
    let mut f = ECompass::new(ECompassParams { tau_secs: 0.5 }).expect("valid parameters");
    let mag = Some(Vector3::new(20.0, 0.0, 40.0));
    f.update(
        0.5,
        Vector3::zeros(),
        Some(Vector3::new(1.0, 0.0, 0.0)),
        mag,
    );
    let before = f.earth_from_body();
    f.update(
        0.5,
        Vector3::zeros(),
        Some(Vector3::new(-1.0, 0.0, 0.0)),
        mag,
    );
    for (name, value) in f.internals().scalars {
        assert!(value.is_finite(), "{name} = {value}");
    }
    assert!(f.inclination_rad().is_none_or(f64::is_finite));
    assert_finite_unit(&f.earth_from_body(), "after the cancelling reading");
    assert_eq!(f.earth_from_body(), before, "no direction, no update");
}

#[test]
fn imulab_at_rest_survives_a_vanishing_time_step() {
    // At rest (here at once: `rest_min_secs` 0) the bias update's measurement variance is
    // density / dt; with dt = 1e-316 s (or 1e-200) it overflowed and its 3 × 3 inverse was NaN,
    // which went into the bias and the scale states (found by `filters`). Such a step is now no
    // measurement.
    let gyro = Vector3::new(0.01, -0.02, 0.3);
    let accel = Some(Vector3::new(0.1, 0.2, -9.8));
    let mag = Some(Vector3::new(20.0, 1.0, 40.0));
    for use_mag in [false, true] {
        for dt in [1.283_989_46e-316, 1e-300, 1e-200] {
            let mut f = build_filter("imulab", use_mag).expect("registered");
            f.set_parameter("rest_min_secs", 0.0).expect("in range");
            f.update(0.01, gyro, accel, mag);
            f.update(dt, gyro, accel, mag);
            let internals = f.internals();
            assert_eq!(internals.rest, Some(true), "at rest");
            for (name, value) in &internals.scalars {
                assert!(
                    value.is_finite(),
                    "dt {dt:e}, 9D {use_mag}: {name} = {value}"
                );
            }
            assert!(
                internals
                    .gyro_bias_rad_per_s
                    .is_some_and(|b| b.iter().all(|v| v.is_finite())),
                "dt {dt:e}: bias {:?}",
                internals.gyro_bias_rad_per_s
            );
            assert_finite_unit(&f.earth_from_body(), "after the tiny step");
        }
    }
}

#[test]
fn a_still_window_of_enormous_gyro_readings_gives_no_infinite_bias() {
    // Equal readings of 8e307 rad/s are "still" (zero spread) and a window of two sums to a
    // finite 1.6e308, but two such windows summed to ∞: the bias came out as ∞ (found by
    // `calib_fits`). Such readings are not rates: their window is skipped like a non-finite
    // one, and a recording of nothing else has no still window.
    use imulab_core::calibration::gyro_bias_at_rest;
    let rest = Vector3::new(0.01, -0.02, 0.005);
    let huge = Vector3::new(0.01, -0.02, 8.0e307);
    let mut readings = vec![huge; 40];
    readings.extend(std::iter::repeat_n(rest, 40));
    let bias = gyro_bias_at_rest(&readings, 2, 0.01).expect("the still, finite half");
    assert_eq!(bias.samples_used, 40);
    assert!((bias.bias_rad_per_s - rest).norm() < 1e-15, "{bias:?}");
    assert!(matches!(
        gyro_bias_at_rest(&[huge; 40], 2, 0.01),
        Err(CalibError::TooFewPoints { .. })
    ));
    // Up to the bound the sums stay finite.
    let big = Vector3::repeat(1e100);
    let b = gyro_bias_at_rest(&[big; 40], 8, 1.0).expect("still");
    assert!(b.bias_rad_per_s.iter().all(|v| v.is_finite()));
    assert!(b.std_rad_per_s.iter().all(|v| v.is_finite()));
}
