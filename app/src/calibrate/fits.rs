//! The 4/7/10/ellipsoid/joint fits side by side, each with a histogram of its residuals.

use imulab_core::calibration::FitModel;

use super::numbers::{fmt_num, fmt_vec};
use super::state::{Comparison, HISTOGRAM_BINS, model_label};

/// Draw the comparison table (`chosen`: the model in force in the main fit).
pub fn table_ui(ui: &mut egui::Ui, comparison: &Comparison, chosen: Option<FitModel>, unit: &str) {
    egui::Grid::new("calibrate_fits")
        .striped(true)
        .num_columns(7)
        .spacing(egui::vec2(12.0, 4.0))
        .show(ui, |ui| {
            for h in [
                "model",
                &format!("hard iron ({unit})"),
                "soft-iron diagonal",
                &format!("B ({unit})"),
                "fit error",
                &format!("residual RMS ({unit})"),
                "residuals",
            ] {
                ui.strong(h);
            }
            ui.end_row();
            for c in &comparison.done {
                let name = model_label(c.model);
                if Some(c.model) == chosen {
                    ui.label(egui::RichText::new(format!("{name} (chosen)")).strong());
                } else {
                    ui.label(name);
                }
                match &c.result {
                    Ok(s) => {
                        let cal = &s.calibration;
                        ui.label(fmt_vec(&cal.hard_iron, 2));
                        let d = cal.soft_iron.diagonal();
                        ui.label(fmt_vec(&d, 3));
                        ui.label(fmt_num(cal.raw_field_strength, 2));
                        ui.label(format!("{} %", fmt_num(cal.fit_error_percent, 2)));
                        ui.label(fmt_num(s.rms, 3));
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
    let (rect, response) = ui.allocate_exact_size(egui::vec2(130.0, 28.0), egui::Sense::hover());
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
