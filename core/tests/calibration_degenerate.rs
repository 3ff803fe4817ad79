//! Degenerate and hostile input: every fit returns a clear error (never a number, never a
//! panic) for too few points, NaN/inf, one cluster, duplicates, a line or a plane; huge
//! outliers are dropped by the pipeline.

use imulab_core::calibration::{
    CalibError, CalibrateOptions, FitModel, MagCalibration, RobustLoss, RobustOptions, calibrate,
    calibrate_accel, coverage, fit_ellipsoid, fit_four, fit_joint, fit_seven, fit_ten,
    gyro_bias_at_rest, inclination, refine,
};
use nalgebra::{Matrix3, Vector3};

type Fit = fn(&[Vector3<f64>]) -> Result<MagCalibration, CalibError>;
const FITS: [(&str, Fit); 4] = [
    ("4", fit_four),
    ("7", fit_seven),
    ("10", fit_ten),
    ("ellipsoid", fit_ellipsoid),
];

/// Points on a sphere (Fibonacci lattice), radius 50 about (10, −20, 30).
fn sphere(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = k as f64 * 2.399_963_229_728_653;
            Vector3::new(r * phi.cos(), r * phi.sin(), z) * 50.0 + Vector3::new(10.0, -20.0, 30.0)
        })
        .collect()
}

fn all_fail(label: &str, pts: &[Vector3<f64>]) {
    for (name, f) in FITS {
        let r = f(pts);
        assert!(r.is_err(), "{label}: fit {name} returned {r:?}");
        println!(
            "{label}: {name}: {}",
            r.err().map(|e| e.to_string()).unwrap_or_default()
        );
    }
    let r = calibrate(pts, None, &CalibrateOptions::default());
    assert!(r.is_err(), "{label}: calibrate returned {r:?}");
    let acc = vec![Vector3::new(0.0, 0.0, 9.8); pts.len()];
    assert!(
        fit_joint(pts, &acc, &RobustOptions::default()).is_err(),
        "{label}: joint"
    );
}

#[test]
fn too_few_points() {
    let s = sphere(200);
    for n in 0..4 {
        all_fail(&format!("{n} points"), &s[..n]);
    }
    assert!(matches!(
        fit_ten(&s[..9]),
        Err(CalibError::TooFewPoints {
            needed: 10,
            got: 9,
            ..
        })
    ));
    assert!(fit_ten(&s[..10]).is_ok());
    // The refinement needs one reading more than its parameters (hard iron and the soft iron's
    // free entries) so that the residual variance has a degree of freedom: 5 for the sphere
    // (4-element), 10 for the full soft iron; exactly that many is enough.
    let plain = RobustOptions {
        loss: RobustLoss::None,
        ..RobustOptions::default()
    };
    for (init, needed) in [
        (fit_four(&s).expect("fit"), 5),
        (fit_ten(&s).expect("fit"), 10),
    ] {
        assert!(
            matches!(
                refine(&s[..needed - 1], &init, &plain),
                Err(CalibError::TooFewPoints { needed: n, got, .. }) if n == needed && got == needed - 1
            ),
            "{:?} with {} readings",
            init.model,
            needed - 1
        );
        let r = refine(&s[..needed], &init, &plain).expect("enough readings");
        assert!((r.calibration.hard_iron - Vector3::new(10.0, -20.0, 30.0)).norm() < 1e-6);
    }
}

#[test]
fn non_finite_values() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = sphere(200);
        s[17].y = bad;
        for (name, f) in FITS {
            assert_eq!(f(&s), Err(CalibError::NonFinite { index: 17 }), "{name}");
        }
        // The pipeline skips the reading and says so.
        let r = calibrate(&s, None, &CalibrateOptions::default()).expect("skips the bad reading");
        assert!(r.rejected.contains(&17));
        assert!(r.warnings.iter().any(|w| w.contains("NaN")));
        assert!((r.calibration.hard_iron - Vector3::new(10.0, -20.0, 30.0)).norm() < 1e-6);
        let all_bad = vec![Vector3::new(bad, bad, bad); 50];
        all_fail("all non-finite", &all_bad);
    }
}

#[test]
fn clusters_lines_planes() {
    all_fail("duplicates", &vec![Vector3::new(1.0, 2.0, 3.0); 500]);
    let cluster: Vec<_> = (0..500)
        .map(|k| {
            Vector3::new(30.0, -10.0, 40.0)
                + Vector3::new(1.0, 0.5, -0.3) * (1e-4 * f64::from(k % 7))
        })
        .collect();
    all_fail("one cluster", &cluster);
    let line: Vec<_> = (0..500)
        .map(|k| Vector3::new(1.0, 2.0, 3.0) * (f64::from(k) - 250.0))
        .collect();
    all_fail("collinear", &line);
    let circle: Vec<_> = (0..500)
        .map(|k| {
            let a = f64::from(k) * 0.1;
            Vector3::new(50.0 * a.cos() + 5.0, 50.0 * a.sin() - 3.0, 12.0)
        })
        .collect();
    all_fail("coplanar (turned about one axis)", &circle);
    match fit_ten(&circle) {
        Err(CalibError::Degenerate { shape, .. }) => assert_eq!(shape, "a plane"),
        other => panic!("expected a plane, got {other:?}"),
    }
    let zeros = vec![Vector3::zeros(); 100];
    all_fail("all zero", &zeros);
}

#[test]
fn huge_values_and_outliers() {
    // A clean sphere scaled to 1e30 is still a sphere: the numbers scale with it.
    let big: Vec<_> = sphere(300).iter().map(|p| p * 1e30).collect();
    for (name, f) in FITS {
        let c = f(&big).expect(name);
        assert!(
            (c.field_strength / 5e31 - 1.0).abs() < 1e-6,
            "{name}: {}",
            c.field_strength
        );
    }
    let huge: Vec<_> = sphere(300).iter().map(|p| p * 1e300).collect();
    for (name, f) in FITS {
        // Either a correct answer or an error, never a panic or NaN.
        if let Ok(c) = f(&huge) {
            assert!(c.field_strength.is_finite(), "{name}");
        }
    }
    // One 1e30 outlier among good readings: the pipeline drops it and recovers the sphere.
    let mut s = sphere(300);
    s[5] = Vector3::new(1e30, -1e30, 1e30);
    let r = calibrate(&s, None, &CalibrateOptions::default()).expect("outlier dropped");
    assert!(r.rejected.contains(&5));
    assert!((r.calibration.hard_iron - Vector3::new(10.0, -20.0, 30.0)).norm() < 1e-6);
    // Disturbed readings (a magnet nearby) are down-weighted by the robust refinement.
    let mut s = sphere(400);
    for p in s.iter_mut().take(40) {
        *p += Vector3::new(15.0, 0.0, 0.0);
    }
    let plain = fit_ten(&s).expect("fit");
    let robust = refine(&s, &plain, &RobustOptions::default()).expect("refine");
    let e_plain = (plain.hard_iron - Vector3::new(10.0, -20.0, 30.0)).norm();
    let e_robust = (robust.calibration.hard_iron - Vector3::new(10.0, -20.0, 30.0)).norm();
    println!(
        "disturbed: plain {e_plain:.3}, robust {e_robust:.3}, outliers {}",
        robust.outliers.len()
    );
    assert!(e_robust < 0.5 * e_plain);
    assert!(robust.outliers.iter().filter(|&&i| i < 40).count() >= 30);
}

#[test]
fn odd_options_and_helpers() {
    let s = sphere(300);
    let c = fit_four(&s).expect("fit");
    for f in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(c.with_field_strength(f).is_err());
        let o = CalibrateOptions {
            field_strength: Some(f),
            ..CalibrateOptions::default()
        };
        assert!(calibrate(&s, None, &o).is_err());
    }
    // Every fit that pairs each magnetometer reading with an accelerometer reading refuses
    // unpaired ones, with both lengths.
    let unpaired = Err(CalibError::LengthMismatch {
        what: "magnetometer and accelerometer readings",
        left: 300,
        right: 10,
    });
    assert_eq!(
        calibrate(&s, Some(&s[..10]), &CalibrateOptions::default()).map(|_| ()),
        unpaired
    );
    assert_eq!(
        fit_joint(&s, &s[..10], &RobustOptions::default()).map(|_| ()),
        unpaired
    );
    assert_eq!(inclination(&c, &s, &s[..10]).map(|_| ()), unpaired);
    let o = CalibrateOptions {
        model: imulab_core::calibration::ModelChoice::Fixed(FitModel::Joint),
        ..CalibrateOptions::default()
    };
    assert!(calibrate(&s, None, &o).is_err());
    // Coverage and inclination on empty or odd input.
    let cv = coverage(&[]);
    assert!((cv.gaps_percent - 100.0).abs() < 1e-9 && (cv.wobble_percent - 100.0).abs() < 1e-9);
    let cv = coverage(&[Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros()]);
    assert!(cv.gaps_percent.is_finite());
    assert!(inclination(&c, &[], &[]).is_err());
    assert!(inclination(&c, &s, &[]).is_err());
    // Accelerometer and gyro helpers.
    assert!(calibrate_accel(&s, 0.0).is_err());
    assert!(calibrate_accel(&[], 9.8).is_err());
    assert!(gyro_bias_at_rest(&[], 10, 0.01).is_err());
    assert!(gyro_bias_at_rest(&[Vector3::zeros(); 5], 1, 0.01).is_err());
}

#[test]
fn coverage_matches_motioncal_regions() {
    use imulab_core::calibration::sphere_region;
    assert_eq!(sphere_region(&Vector3::new(0.0, 0.0, 1.0)), 0);
    assert_eq!(sphere_region(&Vector3::new(0.0, 0.0, -1.0)), 99);
    // Longitude atan2(y, x) + π: the −x axis is longitude 0, region 16 on the equator.
    assert_eq!(sphere_region(&Vector3::new(-1.0, -1e-9, 0.0)), 16);
    assert_eq!(sphere_region(&Vector3::new(-1.0, -1e-9, -0.01)), 50);
    // Every region of a dense sphere is hit, and each is 1/100 of the area.
    let s = sphere(100_000);
    let centred: Vec<_> = s
        .iter()
        .map(|p| p - Vector3::new(10.0, -20.0, 30.0))
        .collect();
    let cv = coverage(&centred);
    assert!(cv.gaps_percent.abs() < 1e-9);
    for c in cv.region_counts {
        assert!((f64::from(c) - 1000.0).abs() < 30.0, "region count {c}");
    }
    assert!(cv.variance_percent < 1e-9);
    assert!(cv.wobble_percent < 0.5, "wobble {}", cv.wobble_percent);
    assert!(cv.send_cal_ready(1.0));
    assert!(!cv.send_cal_ready(5.5));
    // A hemisphere leaves half the regions empty.
    let upper: Vec<_> = centred.iter().filter(|p| p.z > 0.0).copied().collect();
    let cu = coverage(&upper);
    assert!(
        (cu.gaps_percent - 50.0).abs() < 0.5,
        "gaps {}",
        cu.gaps_percent
    );
    assert!(!cu.send_cal_state(1.0, false));
}

#[test]
fn accel_and_gyro_helpers_recover_truth() {
    // Tumbling accelerometer with offset and per-axis scale.
    let offset = Vector3::new(0.12, -0.08, 0.2);
    let scale = Vector3::new(1.02, 0.97, 1.01);
    let s = sphere(500);
    let raw: Vec<_> = s
        .iter()
        .map(|p| {
            let g = (p - Vector3::new(10.0, -20.0, 30.0)) / 50.0 * 9.806_65;
            g.component_div(&scale) + offset
        })
        .collect();
    let cal = calibrate_accel(&raw, 9.806_65).expect("accel");
    assert!((cal.offset - offset).norm() < 1e-6);
    let m = cal.matrix.diagonal();
    assert!((m - scale).norm() < 1e-6, "{m:?}");
    // Six-position session: only offset and scale (7 elements).
    let mut six = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut g = Vector3::zeros();
            g[axis] = sign * 9.806_65;
            for k in 0..20 {
                let jitter = Vector3::new(1.0, -1.0, 0.5) * (1e-3 * f64::from(k % 5));
                six.push(g.component_div(&scale) + offset + jitter);
            }
        }
    }
    let cal6 = calibrate_accel(&six, 9.806_65).expect("six-position");
    assert_eq!(cal6.fit.model, FitModel::Seven);
    assert!((cal6.offset - offset).norm() < 0.01, "{:?}", cal6.offset);
    // Gyro bias from the still part.
    let bias = Vector3::new(0.01, -0.02, 0.005);
    let mut gyro = vec![bias; 200];
    gyro.extend((0..200).map(|k| bias + Vector3::new(1.0, 0.5, -0.3) * (f64::from(k) * 0.1).sin()));
    let b = gyro_bias_at_rest(&gyro, 20, 0.01).expect("still windows");
    assert!((b.bias_rad_per_s - bias).norm() < 1e-12);
    assert_eq!(b.samples_used, 200);
}

#[test]
fn a_tumbling_accelerometer_gets_its_cross_axis_terms() {
    // Readings in every direction (all 100 regions): the full 10-element model, which recovers
    // a symmetric scale-and-cross-axis matrix; a per-axis (7-element) fit would leave the
    // off-diagonal terms, 0.5–1 %, at zero.
    let offset = Vector3::new(0.12, -0.08, 0.2);
    let matrix = Matrix3::new(
        1.02, 0.01, -0.005, //
        0.01, 0.97, 0.008, //
        -0.005, 0.008, 1.01,
    );
    let inverse = matrix.try_inverse().expect("invertible");
    let raw: Vec<_> = sphere(500)
        .iter()
        .map(|p| inverse * ((p - Vector3::new(10.0, -20.0, 30.0)) / 50.0 * 9.806_65) + offset)
        .collect();
    let cal = calibrate_accel(&raw, 9.806_65).expect("accel");
    assert_eq!(cal.fit.model, FitModel::Ten);
    assert!((cal.offset - offset).norm() < 1e-6, "{:?}", cal.offset);
    assert!((cal.matrix - matrix).amax() < 1e-6, "{:?}", cal.matrix);
}

/// `MotionCal`'s `sphere_region` as its `quality.c` writes it: latitude
/// `π/2 − atan2(√(x² + y²), z)` against 1.37046 and 0.74776 rad, longitude `atan2(y, x) + π`.
fn motioncal_sphere_region(v: &Vector3<f64>) -> usize {
    use std::f64::consts::PI;
    let longitude = v.y.atan2(v.x) + PI;
    // `hypot` for √(x² + y²), so that the oracle also holds where the squares overflow.
    let latitude = PI / 2.0 - v.x.hypot(v.y).atan2(v.z);
    let sector = |count: f64, max: f64| (longitude * (count / (2.0 * PI))).floor().clamp(0.0, max);
    if latitude > 1.370_46 {
        0
    } else if latitude < -1.370_46 {
        99
    } else if !(-0.747_76..=0.747_76).contains(&latitude) {
        let r = sector(15.0, 14.0) as usize;
        if latitude > 0.0 { r + 1 } else { r + 84 }
    } else {
        let r = sector(34.0, 33.0) as usize;
        if latitude >= 0.0 { r + 16 } else { r + 50 }
    }
}

#[test]
fn regions_agree_with_motioncals_latitude_form_on_a_fixed_cloud() {
    use imulab_core::calibration::sphere_region;
    // A fixed cloud of directions of all lengths (xorshift), plus points just either side of
    // each zone boundary.
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1_u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut points: Vec<Vector3<f64>> = (0..200_000)
        .map(|_| Vector3::new(next(), next(), next()) * 10_f64.powf(3.0 * next()))
        .enumerate()
        // Some of every magnitude whose squares overflow or underflow.
        .map(|(i, p)| match i % 10 {
            0 => p * 1e200,
            1 => p * 1e-200,
            _ => p,
        })
        .collect();
    for latitude in [1.370_46_f64, 0.747_76, 0.0, -0.747_76, -1.370_46] {
        for offset in [-1e-6, 1e-6] {
            let l = latitude + offset;
            for k in 0..50 {
                let lon = f64::from(k) * 0.1257;
                points.push(Vector3::new(
                    l.cos() * lon.cos(),
                    l.cos() * lon.sin(),
                    l.sin(),
                ));
            }
        }
    }
    let mut counts = [0_usize; 100];
    for p in &points {
        let r = sphere_region(p);
        assert_eq!(r, motioncal_sphere_region(p), "{p:?}");
        counts[r] += 1;
    }
    assert!(counts.iter().all(|&c| c > 0), "every region is hit");
    assert_eq!(sphere_region(&Vector3::zeros()), 0);
}
