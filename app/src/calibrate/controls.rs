//! The Calibrate mode's controls of what the fit does: Apply it to the orientation (or go back
//! to raw readings), and exclude or restore readings with large residuals.

use super::state::{self, MainFit, PointStatus};
use super::{
    APPLY_LABEL, EXCLUDE_LABEL, Exclusions, OUTLIER_SLIDER_LABEL, RESTORE_LABEL, USE_RAW_LABEL,
    numbers,
};
use crate::loaded_recording::LoadedRecording;
use crate::panels::Action;
use imulab_core::calibration::CalibrationReport;

/// The outlier controls: exclude readings with large residuals, restore them.
pub(super) fn outliers_ui(ui: &mut egui::Ui, fit: &MainFit, ex: &mut Exclusions) {
    ui.strong("Outliers");
    ui.add(
        egui::Slider::new(&mut ex.k_sigma, 1.0..=8.0)
            .text(OUTLIER_SLIDER_LABEL)
            .fixed_decimals(1),
    );
    let threshold = ex.k_sigma * fit.rms;
    let would = fit
        .residuals
        .iter()
        .zip(&fit.status)
        .filter(|(r, s)| **s == PointStatus::Used && r.abs() > threshold)
        .count();
    ui.horizontal(|ui| {
        if ui
            .add_enabled(would > 0, egui::Button::new(EXCLUDE_LABEL))
            .on_hover_text(format!(
                "Exclude the {would} used readings with |residual| > {:.1} × RMS and refit",
                ex.k_sigma
            ))
            .clicked()
        {
            for (i, (r, s)) in fit.residuals.iter().zip(&fit.status).enumerate() {
                if *s == PointStatus::Used
                    && r.abs() > threshold
                    && let Some(e) = ex.excluded.get_mut(i)
                {
                    *e = true;
                }
            }
            ex.generation = ex.generation.wrapping_add(1);
        }
        let excluded = ex.count();
        if ui
            .add_enabled(excluded > 0, egui::Button::new(RESTORE_LABEL))
            .on_hover_text(format!(
                "Put the {excluded} excluded readings back and refit"
            ))
            .clicked()
        {
            ex.excluded.iter_mut().for_each(|e| *e = false);
            ex.generation = ex.generation.wrapping_add(1);
        }
    });
    ui.weak(format!(
        "{would} would be excluded (|residual| > {} ); {} excluded now.",
        numbers::fmt_num(threshold, 2),
        ex.count()
    ));
}

/// "Apply to orientation" / "Use raw", and which calibration is in force; `true` when one
/// was clicked.
pub(super) fn apply_ui(
    ui: &mut egui::Ui,
    recording: &LoadedRecording,
    report: &CalibrationReport,
    actions: &mut Vec<Action>,
) -> bool {
    let mut clicked = false;
    ui.strong("Orientation");
    ui.horizontal_wrapped(|ui| {
        if ui
            .button(APPLY_LABEL)
            .on_hover_text("Recompute the fused orientation with these corrected readings")
            .clicked()
        {
            actions.push(Action::SetMagCalibration(Some(report.calibration.clone())));
            clicked = true;
        }
        if ui
            .add_enabled(
                recording.mag_calibration.is_some(),
                egui::Button::new(USE_RAW_LABEL),
            )
            .on_hover_text("Recompute the fused orientation with the raw readings")
            .clicked()
        {
            actions.push(Action::SetMagCalibration(None));
            clicked = true;
        }
    });
    let green = egui::Color32::from_rgb(90, 200, 110);
    match &recording.mag_calibration {
        Some(c) if *c == report.calibration => {
            ui.colored_label(green, "In force: this calibration.");
        }
        Some(c) => {
            ui.colored_label(
                egui::Color32::from_rgb(230, 170, 60),
                format!(
                    "In force: an earlier calibration ({}, B = {}).",
                    state::model_label(c.model),
                    numbers::fmt_field(c.raw_field_strength)
                ),
            );
        }
        None => {
            ui.label("In force: raw readings (no calibration).");
        }
    }
    clicked
}
