//! The Calibrate mode against the local field (`crate::field`): the known field strength's
//! default, counts put in µT on a stated assumption, and the measured field strength and
//! inclination checked against the model's, after NXP's Sensor Fusion Library user guide,
//! section 9.8 (Magnetic Interference): indoor fields vary over short distances, so a fit that
//! disagrees with the model points at the environment, not at the sensor.

use imulab_core::calibration::CalibrationReport;

use super::numbers::{Figures, fmt_num};
use crate::field::LocalField;
use crate::field::panel::{deg_text, ut_text};
use crate::format::{field_angle_text, signed_field_angle_text};

/// Heading of the check.
pub const CHECK_HEADING: &str = "Against the local field";
/// Shown when no place is set.
pub const NO_LOCATION_CHECK: &str = "No location set (Orientation mode, Local field): the \
     field and inclination are not checked against the local field, and no field strength is \
     assumed.";
/// Largest difference of the field strength from the model's that still agrees, fraction.
pub const FIELD_TOLERANCE: f64 = 0.05;
/// Largest difference of the inclination from the model's that still agrees, degrees.
pub const INCLINATION_TOLERANCE_DEG: f64 = 3.0;

/// What a measured value says against the model's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Within the tolerance.
    Agrees,
    /// Outside it: interference, or the wrong place or units.
    Differs,
}

/// The field strength's verdict: within [`FIELD_TOLERANCE`] of the expected total.
pub fn field_verdict(measured_ut: f64, local: &LocalField) -> Verdict {
    let expected = local.field.total_ut();
    if measured_ut.is_finite() && (measured_ut - expected).abs() <= FIELD_TOLERANCE * expected {
        Verdict::Agrees
    } else {
        Verdict::Differs
    }
}

/// The inclination's verdict: within [`INCLINATION_TOLERANCE_DEG`] (or twice the model's
/// uncertainty, where that is larger) of the expected inclination.
pub fn inclination_verdict(measured_rad: f64, local: &LocalField) -> Verdict {
    let tolerance_deg =
        INCLINATION_TOLERANCE_DEG.max(2.0 * local.field.uncertainty.inclination_rad.to_degrees());
    let diff_deg = (measured_rad - local.field.inclination_rad()).to_degrees();
    if diff_deg.is_finite() && diff_deg.abs() <= tolerance_deg {
        Verdict::Agrees
    } else {
        Verdict::Differs
    }
}

/// The known field strength's default, in the readings' unit: the expected total field when a
/// place is set and the readings are in µT (a value in counts cannot come from the model).
pub fn default_field_strength(local: Option<&LocalField>, unit: &str) -> Option<f64> {
    local
        .filter(|_| unit == "µT")
        .map(|l| (l.field.total_ut() * 100.0).round() / 100.0)
}

/// The line under the known-field control: where its default comes from.
pub fn known_field_source_ui(
    ui: &mut egui::Ui,
    local: Option<&LocalField>,
    unit: &str,
    field_strength: Option<f64>,
) {
    let text = match (local, default_field_strength(local, unit)) {
        (Some(l), Some(expected)) => {
            let from = if field_strength.is_some_and(|f| (f - expected).abs() < 0.005) {
                "known field = the expected field"
            } else {
                "expected field"
            };
            format!(
                "{from} {} ({})",
                ut_text(l.field.total_ut(), l.field.uncertainty.total_ut),
                l.source_text()
            )
        }
        (Some(_), None) => "readings in counts: the known field starts at the fitted B (see \
                            the local field check below for µT)"
            .to_owned(),
        (None, _) => "no location set: the known field starts at the fitted B".to_owned(),
    };
    ui.add(egui::Label::new(egui::RichText::new(text).weak()).wrap());
}

fn verdict_label(ui: &mut egui::Ui, verdict: Verdict, agrees: String, differs: String) {
    match verdict {
        Verdict::Agrees => ui.colored_label(egui::Color32::from_rgb(90, 200, 110), agrees),
        Verdict::Differs => ui.colored_label(egui::Color32::from_rgb(230, 170, 60), differs),
    };
}

/// The check of the fit against the local field.
pub fn check_ui(
    ui: &mut egui::Ui,
    local: Option<&LocalField>,
    report: &CalibrationReport,
    figures: &Figures,
    unit: &str,
) {
    ui.strong(CHECK_HEADING);
    let Some(local) = local else {
        ui.add(egui::Label::new(egui::RichText::new(NO_LOCATION_CHECK).weak()).wrap());
        return;
    };
    let f = &local.field;
    ui.add(egui::Label::new(egui::RichText::new(local.source_text()).weak()).wrap());
    let cite = "NXP's Sensor Fusion Library user guide, section 9.8 (Magnetic Interference): \
                indoor fields vary over short distances; move away from laptops, phones, steel";
    let expected = ut_text(f.total_ut(), f.uncertainty.total_ut);
    if unit == "µT" {
        let b = figures.field_b;
        let percent = 100.0 * (b - f.total_ut()) / f.total_ut();
        verdict_label(
            ui,
            field_verdict(b, local),
            format!(
                "field {} µT: agrees with the expected {expected} ({:+.1} %)",
                fmt_num(b, 2),
                percent
            ),
            format!(
                "field {} µT differs from the expected {expected} by {:+.1} %: magnetic \
                 interference, or another place",
                fmt_num(b, 2),
                percent
            ),
        );
    } else {
        // Counts: the sphere's radius is the only scale there is, so the µT figures below
        // rest on the assumption that it is the expected field; the field strength then
        // cannot be checked, the inclination (a ratio-free angle) still can.
        let scale = f.total_ut() / figures.field_b;
        let h = report.calibration.hard_iron * scale;
        ui.label(format!(
            "in µT, assuming the fitted radius B = the expected {:.2} µT: {} µT per count, \
             hard iron ({}, {}, {}) µT",
            f.total_ut(),
            super::numbers::fmt_sig(scale),
            fmt_num(h.x, 2),
            fmt_num(h.y, 2),
            fmt_num(h.z, 2)
        ));
        ui.weak("field strength: not checkable in counts (the assumption sets it)");
    }
    match &figures.inclination {
        Some(i) => {
            let diff = signed_field_angle_text(i.mean_rad - f.inclination_rad());
            let expected = deg_text(f.inclination_rad(), f.uncertainty.inclination_rad);
            let measured = field_angle_text(i.mean_rad);
            verdict_label(
                ui,
                inclination_verdict(i.mean_rad, local),
                format!("inclination {measured}: agrees with the expected {expected} ({diff})"),
                format!(
                    "inclination {measured} differs from the expected {expected} by {diff}: \
                     magnetic interference, a wrong calibration, or another place"
                ),
            );
        }
        None => {
            ui.weak("inclination: needs accelerometer data");
        }
    }
    ui.add(egui::Label::new(egui::RichText::new(cite).weak()).wrap());
}
