//! The Li–Griffiths ellipsoid fit against Magneto 1.4's published answer on jremington's
//! ICM-20948 calibration set (`../shared/data/magcal/`); skips with a notice if absent.

use imulab_core::calibration::{
    CalibrateOptions, FitModel, ModelChoice, calibrate, fit_ellipsoid, fit_four, fit_seven,
    fit_ten, reject_raw_norm_outliers,
};
use nalgebra::{Matrix3, Vector3};
use std::path::PathBuf;

#[path = "shared_data/magneto.rs"]
mod magneto;
mod shared_data;

/// A file of `../shared/data/magcal` (see `shared_data` for what happens when it is absent).
fn data_file(name: &str) -> Option<PathBuf> {
    shared_data::data_path(&format!("magcal/{name}"))
}

/// Parses headerless `x,y,z` lines (counts).
fn read_xyz(name: &str) -> Option<Vec<Vector3<f64>>> {
    let text = std::fs::read_to_string(data_file(name)?).ok()?;
    let mut out = Vec::new();
    for line in text.lines() {
        let v: Vec<f64> = line
            .split(',')
            .filter_map(|s| s.trim().parse::<f64>().ok())
            .collect();
        if v.len() == 3 {
            out.push(Vector3::new(v[0], v[1], v[2]));
        }
    }
    Some(out)
}

/// Magneto 1.4's output in `jremington_cal_mag_1.lis` (Hm = 369.4, 2σ rejection).
fn magneto_answer() -> Option<(Vector3<f64>, Matrix3<f64>)> {
    let text = std::fs::read_to_string(data_file("jremington_cal_mag_1.lis")?).ok()?;
    Some(magneto::parse_lis(&text).expect("B and Ainv in the .lis"))
}

#[test]
fn ellipsoid_fit_reproduces_magneto_on_jremington_icm20948() {
    let (Some(raw), Some((b_magneto, ainv_magneto))) = (
        read_xyz("jremington_icm_20948_cal_mag.csv"),
        magneto_answer(),
    ) else {
        return;
    };
    assert_eq!(raw.len(), 300);
    // Magneto's own pre-step: reject |H| more than 2σ from the mean |H| (it rejected 10).
    let (kept, rejected) = reject_raw_norm_outliers(&raw, 2.0);
    assert_eq!(
        rejected,
        vec![73, 74, 100, 101, 102, 238, 239, 240, 241, 242]
    );
    let fit = fit_ellipsoid(&kept).expect("ellipsoid fit");
    let cal = fit.with_field_strength(369.4).expect("rescale");
    let db = (cal.hard_iron - b_magneto).amax();
    let da = (cal.soft_iron - ainv_magneto).amax();
    println!(
        "Magneto B {:?} ours {:?} (max diff {db:.3} counts)",
        b_magneto.as_slice(),
        cal.hard_iron.as_slice()
    );
    println!(
        "Magneto Ainv {ainv_magneto:.5} ours {:.5} (max diff {da:.5})",
        cal.soft_iron
    );
    assert!(db <= 0.5, "hard iron differs by {db} counts");
    assert!(da <= 0.005, "Ainv differs by {da}");

    // The same through the pipeline (no refinement, Magneto's field).
    let report = calibrate(
        &kept,
        None,
        &CalibrateOptions {
            model: ModelChoice::Fixed(FitModel::Ellipsoid),
            field_strength: Some(369.4),
            robust: None,
            units_are_ut: false,
            ..CalibrateOptions::default()
        },
    )
    .expect("pipeline");
    assert!((report.calibration.hard_iron - b_magneto).amax() <= 0.5);
    assert!((report.calibration.soft_iron - ainv_magneto).amax() <= 0.005);
    assert!(report.uncertainty.is_some());

    // The NXP fits land close to it too (full coverage of a clean set).
    for f in [fit_four, fit_seven, fit_ten] {
        let c = f(&kept).expect("nxp fit");
        println!(
            "NXP {:>2}: hard iron {:?}, B {:.1}, fit error {:.2} %",
            c.model.as_str(),
            c.hard_iron.as_slice(),
            c.field_strength,
            c.fit_error_percent
        );
        assert!((c.hard_iron - b_magneto).amax() < 15.0);
    }
}
