//! The calibration in numbers, each with its unit, next to the model's equation. The text
//! functions are public so the UI tests can find exactly what is shown.

use imulab_core::calibration::{CalibrationReport, FieldCheck, MagCalibration};
use nalgebra::Vector3;

use super::state::model_label;

/// The model, stated wherever its numbers appear.
pub const EQUATION: &str = "m_cal = soft_iron · (m_raw − hard_iron)";

/// A number with `digits` decimals, or `—` if not finite.
pub fn fmt_num(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "—".to_owned()
    }
}

/// A number with two significant digits (for uncertainties), or `—` if not finite.
pub fn fmt_sig(v: f64) -> String {
    if !v.is_finite() {
        return "—".to_owned();
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let digits = (1.0 - v.abs().log10().floor()).clamp(0.0, 9.0) as usize;
    format!("{v:.digits$}")
}

/// `(x, y, z)` with `digits` decimals.
pub fn fmt_vec(v: &Vector3<f64>, digits: usize) -> String {
    format!(
        "({}, {}, {})",
        fmt_num(v.x, digits),
        fmt_num(v.y, digits),
        fmt_num(v.z, digits)
    )
}

/// `"hard_iron = (x, y, z) µT"`.
pub fn hard_iron_text(cal: &MagCalibration, unit: &str) -> String {
    format!("hard_iron = {} {unit}", fmt_vec(&cal.hard_iron, 2))
}

/// Row `row` (0–2) of the soft iron, `"[a, b, c]"`.
pub fn soft_iron_row_text(cal: &MagCalibration, row: usize) -> String {
    let s = &cal.soft_iron;
    let r = row.min(2);
    format!(
        "[{}, {}, {}]",
        fmt_num(s[(r, 0)], 4),
        fmt_num(s[(r, 1)], 4),
        fmt_num(s[(r, 2)], 4)
    )
}

/// `"B = 48.65 µT"`: the fitted field strength (determinant-1 soft iron).
pub fn field_text(cal: &MagCalibration, unit: &str) -> String {
    format!("B = {} {unit}", fmt_num(cal.raw_field_strength, 2))
}

/// `"fit error 0.61 %"` (NXP's definition).
pub fn fit_error_text(cal: &MagCalibration) -> String {
    format!("fit error {} %", fmt_num(cal.fit_error_percent, 2))
}

/// `"samples used 2990 of 3000"`.
pub fn samples_used_text(cal: &MagCalibration, input_count: usize) -> String {
    format!("samples used {} of {input_count}", cal.samples_used)
}

/// `"inclination 67.0° ± 0.3°"`.
pub fn inclination_text(report: &CalibrationReport) -> Option<String> {
    report.inclination.map(|i| {
        format!(
            "inclination {}° ± {}°",
            fmt_num(i.mean_rad.to_degrees(), 1),
            fmt_num(i.std_rad.to_degrees(), 1)
        )
    })
}

/// Draw the numbers of `report` (`input_count`: readings given to the fit, `excluded`: how
/// many of them the user excluded).
pub fn numbers_ui(
    ui: &mut egui::Ui,
    report: &CalibrationReport,
    unit: &str,
    input_count: usize,
    excluded: usize,
) {
    let cal = &report.calibration;
    ui.label(egui::RichText::new(EQUATION).monospace().strong());
    ui.label(format!("model: {}", model_label(cal.model)));
    ui.label(hard_iron_text(cal, unit));
    if let Some(u) = &report.uncertainty {
        let h = &u.hard_iron_sigma;
        ui.weak(format!(
            "  ± ({}, {}, {}) {unit} (1σ)",
            fmt_sig(h.x),
            fmt_sig(h.y),
            fmt_sig(h.z)
        ));
    }
    let scaled = (cal.field_strength - cal.raw_field_strength).abs()
        > 1e-9 * cal.raw_field_strength.abs().max(1.0);
    ui.label(if scaled {
        format!(
            "soft_iron (scaled so |m_cal| = {} {unit}):",
            fmt_num(cal.field_strength, 2)
        )
    } else {
        "soft_iron (determinant 1):".to_owned()
    });
    for row in 0..3 {
        ui.monospace(soft_iron_row_text(cal, row));
    }
    ui.label(field_text(cal, unit));
    if let Some(u) = &report.uncertainty {
        ui.weak(format!(
            "  ± {} {unit} (1σ); weighted residual RMS {} {unit}",
            fmt_sig(u.field_strength_sigma),
            fmt_num(u.residual_rms, 3)
        ));
    }
    match report.field_check {
        Some(FieldCheck::Plausible) => {
            ui.colored_label(
                egui::Color32::from_rgb(90, 200, 110),
                "plausible for Earth (22–67 µT)",
            );
        }
        Some(FieldCheck::TooWeak) => {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 70),
                "weaker than anywhere on Earth (< 22 µT)",
            );
        }
        Some(FieldCheck::TooStrong) => {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 70),
                "stronger than anywhere on Earth (> 67 µT)",
            );
        }
        Some(FieldCheck::Invalid) => {
            ui.colored_label(egui::Color32::from_rgb(230, 80, 70), "not a number");
        }
        None => {
            ui.weak("units unknown (counts): no plausibility check");
        }
    }
    match inclination_text(report) {
        Some(t) => {
            ui.label(t);
        }
        None => {
            ui.weak("inclination: needs accelerometer data");
        }
    }
    ui.label(fit_error_text(cal));
    ui.label(samples_used_text(cal, input_count));
    let rejected = report.rejected.len();
    if rejected > 0 || excluded > 0 {
        ui.weak(format!(
            "  {excluded} excluded by you; {rejected} not used by the fit (NaN, gross \
             outliers, robust weight < 0.5; grey in the clouds)"
        ));
    }
    for w in &report.warnings {
        ui.colored_label(
            egui::Color32::from_rgb(230, 170, 60),
            format!("warning: {w}"),
        );
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn significant_digits() {
        assert_eq!(super::fmt_sig(0.000_412_3), "0.00041");
        assert_eq!(super::fmt_sig(0.0123), "0.012");
        assert_eq!(super::fmt_sig(2.345), "2.3");
        assert_eq!(super::fmt_sig(123.4), "123");
        assert_eq!(super::fmt_sig(0.0), "0");
        assert_eq!(super::fmt_sig(f64::NAN), "—");
    }
}
