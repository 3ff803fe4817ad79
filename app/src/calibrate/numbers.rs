//! The calibration in numbers, each with its unit, next to the model's equation.
//!
//! Every figure of a fit (fit error, gaps, variance, wobble, residual RMS, field strength,
//! inclination, readings used) is computed once, when the fit finishes, into [`Figures`], and
//! every panel shows it through the one formatter of that figure below, so the same figure reads
//! the same everywhere. The text functions are public so the UI tests can find exactly what is
//! shown.

use imulab_core::calibration::{
    CalibrationReport, Coverage, FieldCheck, FitModel, Inclination, MagCalibration,
};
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

/// Every figure of one fit, computed once when the fit finishes.
///
/// Which readings: the fit is run on the readings given to it minus the ones the user
/// excluded; the core then drops non-finite readings and gross outliers (what is left is
/// [`Self::samples_used`], the count the exports carry, over which the NXP fit error is
/// weighted) and the robust refinement weighs some below 0.5 (drawn grey). The coverage figures
/// and the residual RMS are over the readings that remain, [`Self::in_colour`] of them.
#[derive(Clone, Debug, PartialEq)]
pub struct Figures {
    /// The model fitted.
    pub model: FitModel,
    /// Readings given to the fit (after thinning, before the user's exclusions).
    pub given: usize,
    /// Readings the user excluded.
    pub excluded: usize,
    /// Readings the fit used (after non-finite readings and gross outliers were dropped).
    pub samples_used: usize,
    /// Of those, the readings the robust refinement kept (weight ≥ 0.5): the coverage figures
    /// and the residual RMS are over these.
    pub in_colour: usize,
    /// NXP's fit error, percent.
    pub fit_error_percent: f64,
    /// `MotionCal`'s coverage metrics and region counts.
    pub coverage: Coverage,
    /// RMS of `|m_cal| − field_strength`, readings' units.
    pub residual_rms: f64,
    /// The fitted field strength `B` (determinant-1 soft iron), readings' units.
    pub field_b: f64,
    /// Inclination against the accelerometer, if there is one.
    pub inclination: Option<Inclination>,
    /// Whether `MotionCal` would enable Send Cal (all four metrics below its limits).
    pub send_cal_ready: bool,
}

impl Figures {
    /// The figures of a core report, with the residual RMS over its used readings and the
    /// counts of readings given and excluded.
    pub fn of(
        report: &CalibrationReport,
        residual_rms: f64,
        given: usize,
        excluded: usize,
    ) -> Self {
        let cal = &report.calibration;
        Self {
            model: cal.model,
            given,
            excluded,
            samples_used: cal.samples_used,
            in_colour: report.coverage.count,
            fit_error_percent: cal.fit_error_percent,
            coverage: report.coverage.clone(),
            residual_rms,
            field_b: cal.raw_field_strength,
            inclination: report.inclination,
            send_cal_ready: report.coverage.send_cal_ready(cal.fit_error_percent),
        }
    }

    /// Regions with no reading.
    pub fn empty_regions(&self) -> usize {
        self.coverage
            .region_counts
            .iter()
            .filter(|c| **c == 0)
            .count()
    }

    /// Regions with one or two readings.
    pub fn thin_regions(&self) -> usize {
        self.coverage
            .region_counts
            .iter()
            .filter(|c| (1..3).contains(*c))
            .count()
    }
}

/// A coverage metric (gaps, variance, wobble), one decimal: `"12.3 %"`.
pub fn fmt_percent(v: f64) -> String {
    format!("{} %", fmt_num(v, 1))
}

/// NXP's fit error, two decimals: `"1.94 %"`.
pub fn fmt_fit_error(v: f64) -> String {
    format!("{} %", fmt_num(v, 2))
}

/// A field strength or hard-iron component, two decimals.
pub fn fmt_field(v: f64) -> String {
    fmt_num(v, 2)
}

/// A residual RMS, three decimals.
pub fn fmt_rms(v: f64) -> String {
    fmt_num(v, 3)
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
    format!("B = {} {unit}", fmt_field(cal.raw_field_strength))
}

/// What the calibrated readings' field strength reads as: `"|m_cal| = 50.00 µT"` where the
/// soft iron is scaled to a known field (as the soft-iron line says it), else [`field_text`].
pub fn calibrated_field_text(cal: &MagCalibration, unit: &str) -> String {
    if soft_iron_is_scaled(cal) {
        format!("|m_cal| = {} {unit}", fmt_field(cal.field_strength))
    } else {
        field_text(cal, unit)
    }
}

/// The soft iron is scaled so that `|m_cal|` is a field strength other than the fitted `B`.
fn soft_iron_is_scaled(cal: &MagCalibration) -> bool {
    (cal.field_strength - cal.raw_field_strength).abs()
        > 1e-9 * cal.raw_field_strength.abs().max(1.0)
}

/// `"fit error 0.61 %"` (NXP's definition).
pub fn fit_error_text(fit_error_percent: f64) -> String {
    format!("fit error {}", fmt_fit_error(fit_error_percent))
}

/// `"gaps 12.3 %"` (`MotionCal`'s gap metric).
pub fn gaps_text(gaps_percent: f64) -> String {
    format!("gaps {}", fmt_percent(gaps_percent))
}

/// `"variance 1.2 %"`.
pub fn variance_text(variance_percent: f64) -> String {
    format!("variance {}", fmt_percent(variance_percent))
}

/// `"wobble 0.8 %"`.
pub fn wobble_text(wobble_percent: f64) -> String {
    format!("wobble {}", fmt_percent(wobble_percent))
}

/// `"residual RMS 0.512 µT"`.
pub fn rms_text(rms: f64, unit: &str) -> String {
    format!("residual RMS {} {unit}", fmt_rms(rms))
}

/// `"samples used 2990 of 3000"`.
pub fn samples_used_text(samples_used: usize, given: usize) -> String {
    format!("samples used {samples_used} of {given}")
}

/// `"inclination 67.0° ± 0.3°"`.
pub fn inclination_text(report: &CalibrationReport) -> Option<String> {
    report.inclination.as_ref().map(inclination_value_text)
}

fn inclination_value_text(i: &Inclination) -> String {
    format!(
        "inclination {}",
        crate::format::field_angle_pm_text(i.mean_rad, i.std_rad)
    )
}

/// Draw the numbers of `report` (`figures`: its figures).
pub fn numbers_ui(ui: &mut egui::Ui, report: &CalibrationReport, figures: &Figures, unit: &str) {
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
    ui.label(if soft_iron_is_scaled(cal) {
        format!(
            "soft_iron (scaled so |m_cal| = {} {unit}):",
            fmt_field(cal.field_strength)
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
            "  ± {} {unit} (1σ)",
            fmt_sig(u.field_strength_sigma)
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
    match &figures.inclination {
        Some(i) => {
            ui.label(inclination_value_text(i));
        }
        None => {
            ui.weak("inclination: needs accelerometer data");
        }
    }
    ui.label(fit_error_text(figures.fit_error_percent));
    ui.label(rms_text(figures.residual_rms, unit));
    ui.label(samples_used_text(figures.samples_used, figures.given));
    let dropped = figures.given - figures.excluded.min(figures.given);
    let dropped = dropped.saturating_sub(figures.samples_used);
    let grey = figures.samples_used.saturating_sub(figures.in_colour);
    ui.weak(format!(
        "  {} excluded by you, {dropped} dropped (not finite or gross outliers), {grey} weighted \
         below 0.5 by the robust refinement (grey in the clouds). Coverage and residual RMS: \
         over the {} readings in colour.",
        figures.excluded, figures.in_colour
    ));
    for w in &report.warnings {
        ui.colored_label(
            egui::Color32::from_rgb(230, 170, 60),
            format!("warning: {w}"),
        );
    }
}

#[cfg(test)]
mod tests {
    use imulab_core::calibration::MagCalibration;

    #[test]
    fn the_calibrated_field_reads_as_the_soft_iron_line_says_it() {
        // Fitted B = 48.66; the soft iron scaled to a known 50 µT, or not.
        let fitted = MagCalibration {
            raw_field_strength: 48.66,
            ..MagCalibration::identity(48.66)
        };
        assert_eq!(super::calibrated_field_text(&fitted, "µT"), "B = 48.66 µT");
        let scaled = MagCalibration {
            field_strength: 50.0,
            ..fitted.clone()
        };
        assert_eq!(
            super::calibrated_field_text(&scaled, "µT"),
            "|m_cal| = 50.00 µT"
        );
        assert_eq!(super::field_text(&scaled, "µT"), "B = 48.66 µT");
    }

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
