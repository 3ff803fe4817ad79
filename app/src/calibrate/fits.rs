//! The 4/7/10/ellipsoid/joint fits side by side, each with a histogram of its residuals.

use imulab_core::calibration::FitModel;

use super::numbers::{fmt_field, fmt_fit_error, fmt_num, fmt_rms, fmt_vec};
use super::state::{Comparison, HISTOGRAM_BINS, model_label};

/// The table's column headers (short, with their units) and what each means (hover text).
fn headers(unit: &str) -> [(String, String); 7] {
    [
        ("model".to_owned(), "The fitted model".to_owned()),
        (
            format!("hard iron ({unit})"),
            "The hard-iron offset subtracted from every reading".to_owned(),
        ),
        (
            "soft diag".to_owned(),
            "The diagonal of the soft-iron matrix (dimensionless)".to_owned(),
        ),
        (
            format!("B ({unit})"),
            "The fitted field strength (determinant-1 soft iron)".to_owned(),
        ),
        (
            "fit err".to_owned(),
            "NXP's fit error, percent (MotionCal's Send Cal wants < 5 %)".to_owned(),
        ),
        (
            format!("RMS ({unit})"),
            "Residual RMS: the RMS of |m_cal| − B over the readings in colour".to_owned(),
        ),
        (
            "residuals".to_owned(),
            "Histogram of |m_cal| − B (hover it for its range)".to_owned(),
        ),
    ]
}

/// Draw the comparison table (`chosen`: the model in force in the main fit). `compact` (a
/// narrow column) lists each fit on its own wrapped lines instead of a wide grid.
pub fn table_ui(
    ui: &mut egui::Ui,
    comparison: &Comparison,
    chosen: Option<FitModel>,
    unit: &str,
    compact: bool,
) {
    let heads = headers(unit);
    if compact {
        for c in &comparison.done {
            let name = model_label(c.model);
            let title = if Some(c.model) == chosen {
                egui::RichText::new(format!("{name} (chosen)")).strong()
            } else {
                egui::RichText::new(name).strong()
            };
            ui.label(title);
            match &c.result {
                Ok(s) => {
                    let f = &s.figures;
                    ui.horizontal_wrapped(|ui| {
                        ui.label(format!("fit error {}", fmt_fit_error(f.fit_error_percent)));
                        ui.label(format!("· RMS {} {unit}", fmt_rms(f.residual_rms)));
                        ui.label(format!("· B {} {unit}", fmt_field(f.field_b)));
                        histogram(ui, &s.histogram, s.range, unit);
                    });
                    ui.weak(format!(
                        "hard iron {} {unit}",
                        fmt_vec(&s.calibration.hard_iron, 2)
                    ));
                }
                Err(e) => {
                    ui.colored_label(
                        egui::Color32::from_rgb(230, 120, 90),
                        format!("failed: {e}"),
                    );
                }
            }
            ui.add_space(4.0);
        }
    } else {
        egui::Grid::new("calibrate_fits")
            .striped(true)
            .num_columns(7)
            .spacing(egui::vec2(10.0, 4.0))
            .show(ui, |ui| {
                for (h, hover) in &heads {
                    ui.strong(h).on_hover_text(hover);
                }
                ui.end_row();
                for c in &comparison.done {
                    let name = model_label(c.model);
                    if Some(c.model) == chosen {
                        ui.label(egui::RichText::new(format!("• {name}")).strong())
                            .on_hover_text("The fit in force (the numbers on the left)");
                    } else {
                        ui.label(name);
                    }
                    match &c.result {
                        Ok(s) => {
                            let cal = &s.calibration;
                            let f = &s.figures;
                            ui.label(fmt_vec(&cal.hard_iron, 2));
                            let d = cal.soft_iron.diagonal();
                            ui.label(fmt_vec(&d, 3));
                            ui.label(fmt_field(f.field_b));
                            ui.label(fmt_fit_error(f.fit_error_percent));
                            ui.label(fmt_rms(f.residual_rms));
                            histogram(ui, &s.histogram, s.range, unit);
                        }
                        Err(e) => {
                            ui.colored_label(egui::Color32::from_rgb(230, 120, 90), "failed")
                                .on_hover_text(e);
                            for _ in 0..5 {
                                ui.label("");
                            }
                        }
                    }
                    ui.end_row();
                }
            });
    }
    if !comparison.pending.is_empty() {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.weak(format!(
                "{} more fits to compute…",
                comparison.pending.len()
            ));
        });
    }
}

/// A small bar chart of residual counts over `±range` (end bins include what lies beyond,
/// drawn in red when non-empty).
fn histogram(ui: &mut egui::Ui, bins: &[u32; HISTOGRAM_BINS], range: f64, unit: &str) {
    let (rect, response) = ui.allocate_exact_size(egui::vec2(90.0, 24.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(30));
    let max = bins.iter().copied().max().unwrap_or(0).max(1);
    let w = rect.width() / HISTOGRAM_BINS as f32;
    for (k, &count) in bins.iter().enumerate() {
        if count == 0 {
            continue;
        }
        let h = (count as f32 / max as f32) * (rect.height() - 2.0);
        let x0 = rect.left() + k as f32 * w;
        let bar = egui::Rect::from_min_max(
            egui::pos2(x0 + 0.5, rect.bottom() - h),
            egui::pos2(x0 + w - 0.5, rect.bottom()),
        );
        let edge = k == 0 || k + 1 == HISTOGRAM_BINS;
        let color = if edge {
            egui::Color32::from_rgb(230, 90, 80)
        } else {
            egui::Color32::from_rgb(110, 170, 240)
        };
        painter.rect_filled(bar, 0.0, color);
    }
    painter.line_segment(
        [rect.center_top(), rect.center_bottom()],
        egui::Stroke::new(1.0, egui::Color32::from_white_alpha(60)),
    );
    response.on_hover_text(format!(
        "|m_cal| − B from −{r} to +{r} {unit} ({HISTOGRAM_BINS} bins; red: at or beyond the ends)",
        r = fmt_num(range, 2)
    ));
}
