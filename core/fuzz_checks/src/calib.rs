//! Every calibration fit on arbitrary point sets.

use imulab_core::calibration::export::{ExportFormat, export, import};
use imulab_core::calibration::{
    CalibrateOptions, CalibrationReport, FitModel, LiveBuffer, LiveOptions, MagCalibration,
    ModelChoice, RobustLoss, RobustOptions, calibrate, calibrate_accel, coverage, fit_ellipsoid,
    fit_four, fit_joint, fit_seven, fit_ten, gyro_bias_at_rest, inclination, refine,
    reject_raw_norm_outliers,
};
use nalgebra::Vector3;

use crate::Input;

/// Point `i` of `n` on a Fibonacci sphere (evenly spread unit vectors).
fn fibonacci(i: usize, n: usize) -> Vector3<f64> {
    let n = n.max(1) as f64;
    let z = 1.0 - (2.0 * i as f64 + 1.0) / n;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = i as f64 * 2.399_963_229_728_653;
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The point set: a count, a base shape (sphere, half sphere, plane, line, one cluster, or
/// raw numbers) with a centre and per-axis scale from the input, then per point: kept,
/// replaced by arbitrary numbers (NaN, inf, 1e30 …) or a duplicate of the previous point.
/// The accelerometer readings pair with it: a constant angle to the field direction, spoilt
/// the same way.
fn point_sets(input: &mut Input<'_>) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let count_byte = input.byte();
    let count = match input.byte() % 4 {
        0 => usize::from(count_byte % 8),
        1 => usize::from(count_byte),
        2 => 40 + usize::from(count_byte % 64),
        _ => 150 + usize::from(count_byte % 64),
    };
    let shape = input.byte() % 6;
    let center = input.vec3();
    let scale = Vector3::new(input.f64(), input.f64(), input.f64()).map(|s| 50.0 + s);
    let spice = input.byte();
    let (mut mag, mut accel) = (Vec::with_capacity(count), Vec::with_capacity(count));
    for i in 0..count {
        let u = fibonacci(i, count);
        let base = match shape {
            0 => u,
            1 => Vector3::new(u.x, u.y, u.z.abs()),
            2 => Vector3::new(u.x, u.y, 0.0).normalize(),
            3 => Vector3::new(u.z, 0.0, 0.0),
            4 => Vector3::new(1.0, 0.0, 0.0),
            _ => Vector3::zeros(),
        };
        let mut m = center + base.component_mul(&scale);
        let w = u.cross(&Vector3::new(0.3, -0.5, 0.8)).normalize();
        let mut a = -9.8 * (0.5 * u + 0.866 * w);
        let b = input.byte();
        if shape == 5 || b < spice / 2 {
            m = input.vec3();
        } else if b < spice {
            m[usize::from(b % 3)] = input.f64();
        } else if b == 255 {
            m = mag.last().copied().unwrap_or(m);
        }
        if b == 254 {
            a = input.vec3();
        }
        mag.push(m);
        accel.push(a);
    }
    (mag, accel)
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A calibration that a fit returned must be finite, with a positive field strength and a
/// symmetric positive-definite soft iron.
fn check_calibration(what: &str, cal: &MagCalibration, count: usize) {
    let s = &cal.soft_iron;
    assert!(
        finite3(&cal.hard_iron)
            && s.iter().all(|x| x.is_finite())
            && cal.field_strength.is_finite()
            && cal.field_strength > 0.0
            && cal.raw_field_strength.is_finite()
            && cal.raw_field_strength > 0.0
            && cal.fit_error_percent.is_finite()
            && cal.fit_error_percent >= 0.0,
        "{what}: not finite: {cal:?}"
    );
    assert!(cal.samples_used <= count, "{what}: samples_used {cal:?}");
    let asym = (s - s.transpose()).abs().max();
    assert!(
        asym <= 1e-9 * s.abs().max().max(1e-300),
        "{what}: soft iron not symmetric: {s:?}"
    );
    // Scaled first: a soft iron of 1e-310 (a tiny known field) is fine but its determinant
    // underflows.
    assert!(
        (s / s.abs().max()).determinant() > 0.0,
        "{what}: soft iron not positive definite: {s:?}"
    );
}

fn check_report(what: &str, report: &CalibrationReport, count: usize) {
    check_calibration(what, &report.calibration, count);
    if let Some(u) = &report.uncertainty {
        assert!(
            !u.residual_rms.is_nan()
                && !u.field_strength_sigma.is_nan()
                && !u.hard_iron_sigma.iter().any(|x| x.is_nan()),
            "{what}: NaN uncertainty {u:?}"
        );
    }
    assert!(
        report.rejected.iter().all(|&i| i < count),
        "{what}: rejected index out of range"
    );
    // Every export can be written and read back with finite numbers.
    for format in ExportFormat::ALL {
        let bytes = match export(report, format) {
            Ok(bytes) => bytes,
            Err(e) => {
                // Only the MotionCal packet's f32 can refuse a finite calibration.
                assert_eq!(
                    format,
                    ExportFormat::MotionCal,
                    "{what}: {format:?} export: {e}"
                );
                continue;
            }
        };
        if let Ok(back) = import(format, &bytes) {
            assert!(
                finite3(&back.hard_iron) && back.soft_iron.iter().all(|x| x.is_finite()),
                "{what}: {format:?} import not finite: {back:?}"
            );
        }
        let _ = import(format, &bytes[..bytes.len() / 2]);
    }
}

fn robust_options(input: &mut Input<'_>) -> RobustOptions {
    let loss = match input.byte() % 4 {
        0 => RobustLoss::None,
        1 => RobustLoss::Huber { k: input.f64() },
        2 => RobustLoss::Tukey { c: input.f64() },
        _ => RobustOptions::default().loss,
    };
    RobustOptions {
        loss,
        // Bounded so that one input stays fast.
        max_iterations: usize::from(input.byte() % 12),
        inclination_weight: if input.byte().is_multiple_of(2) {
            1.0
        } else {
            input.f64()
        },
    }
}

/// `calib_fits`: the NXP 4/7/10-element fits, the ellipsoid fit, the robust refinement of
/// each, the joint fit, the automatic pipeline (each model, with and without accelerometer,
/// options from the input), the accelerometer calibration, the gyro bias at rest, Magneto's
/// outlier rejection, the live buffer, coverage and inclination, on point sets with NaN, inf,
/// 1e30, duplicates, planes, lines and 0–7 points: each result is an error or a finite
/// calibration (positive field, symmetric positive-definite soft iron), never a panic; and
/// every export of a report imports back finite.
pub fn calib_fits(data: &[u8]) {
    let mut input = Input::new(data);
    let (mag, accel) = point_sets(&mut input);
    let n = mag.len();
    let opts = robust_options(&mut input);

    let algebraic = [
        ("fit_four", fit_four(&mag)),
        ("fit_seven", fit_seven(&mag)),
        ("fit_ten", fit_ten(&mag)),
        ("fit_ellipsoid", fit_ellipsoid(&mag)),
    ];
    let field = input.f64();
    for (what, result) in &algebraic {
        if let Ok(cal) = result {
            check_calibration(what, cal, n);
            if let Ok(fit) = refine(&mag, cal, &opts) {
                check_calibration(&format!("refine({what})"), &fit.calibration, n);
                let bad: Vec<_> = fit
                    .weights
                    .iter()
                    .filter(|w| !(0.0..=1.0).contains(*w))
                    .collect();
                assert!(
                    bad.is_empty(),
                    "refine({what}): weights outside [0, 1]: {bad:?} ({opts:?})"
                );
            }
            if let Ok(scaled) = cal.with_field_strength(field) {
                check_calibration(&format!("{what}.with_field_strength"), &scaled, n);
            }
            let _ = inclination(cal, &mag, &accel);
            let _ = coverage(&cal.apply_all(&mag));
        }
    }
    if let Ok(joint) = fit_joint(&mag, &accel, &opts) {
        check_calibration("fit_joint", &joint.calibration, n);
        assert!(joint.inclination_rad.is_finite(), "joint inclination");
    }

    let model = match input.byte() % 7 {
        0 => ModelChoice::Fixed(FitModel::Four),
        1 => ModelChoice::Fixed(FitModel::Seven),
        2 => ModelChoice::Fixed(FitModel::Ten),
        3 => ModelChoice::Fixed(FitModel::Ellipsoid),
        4 => ModelChoice::Fixed(FitModel::Joint),
        _ => ModelChoice::Auto,
    };
    let flags = input.byte();
    let options = CalibrateOptions {
        model,
        field_strength: (flags & 1 != 0).then_some(field),
        robust: (flags & 2 == 0).then_some(opts),
        gross_outlier_factor: if flags & 4 == 0 { 5.0 } else { input.f64() },
        units_are_ut: flags & 8 == 0,
    };
    let with_accel = flags & 16 != 0;
    if let Ok(report) = calibrate(&mag, with_accel.then_some(&accel[..]), &options) {
        check_report("calibrate", &report, n);
    }

    if let Ok(acc) = calibrate_accel(&mag, 9.806_65) {
        check_calibration("calibrate_accel", &acc.fit, n);
    }
    let window = usize::from(input.byte() % 16);
    if let Ok(bias) = gyro_bias_at_rest(&mag, window, input.f64()) {
        assert!(
            finite3(&bias.bias_rad_per_s) && !bias.std_rad_per_s.iter().any(|x| x.is_nan()),
            "gyro bias {bias:?}"
        );
    }
    let (kept, rejected) = reject_raw_norm_outliers(&mag, input.f64());
    assert_eq!(
        kept.len() + rejected.len(),
        n,
        "outlier rejection lost points"
    );

    let mut live = LiveBuffer::new(LiveOptions {
        capacity: usize::from(input.byte()) + 1,
        min_spacing_fraction: input.f64(),
        max_age: u64::from(input.byte()),
        fit_error_half_life: u64::from(input.byte()),
    });
    // At most 8 refits (each is a full fit): one input stays fast.
    let every = (usize::from(input.byte() % 64) + 1).max(n / 8);
    for (i, m) in mag.iter().enumerate() {
        let _ = live.push(*m);
        if i % every == 0 {
            let _ = live.refit();
            if let Some(cal) = live.calibration() {
                check_calibration("live refit", cal, n);
            }
        }
    }
    assert!(live.points().len() <= n);
}
