//! The reference orientation: the "Load reference…" button, what is loaded (frame,
//! coverage, notes), the RMS error table (filter × total / heading / inclination, BROAD's
//! metrics) and the error-over-time plot of every running filter (see
//! [`crate::reference`]). The plot's data cover the whole recording, decimated once per refresh
//! ([`crate::reference::PLOT_BUCKETS`] min/max pairs per line), so a frame only draws the part
//! in view.

use imulab_core::filter::EarthFrame;

use super::Action;
use super::plots::{self, MinMax, TIME_AXIS_HINT, TimeAxis};
use crate::orientation::FILTER_COLOURS;
use crate::reference::{FrameChoice, ReferenceTrack};

/// Heading of the section.
pub const REFERENCE_HEADING: &str = "Reference";
/// Label of the button that loads a reference file.
pub const LOAD_REFERENCE_LABEL: &str = "Load reference…";
/// Label of the button that removes the reference.
pub const CLEAR_REFERENCE_LABEL: &str = "Clear";
/// Title of the error plot.
pub const ERROR_PLOT_TITLE: &str = "Error vs reference (°)";
/// Names of the three error components, in the order of [`crate::reference::FilterScore::plot`].
pub const COMPONENTS: [&str; 3] = ["total", "heading", "inclination"];
/// Id salt of the RMSE table's grid.
pub const RMSE_GRID: &str = "reference_rmse";

fn colour(i: usize) -> egui::Color32 {
    let [r, g, b] = FILTER_COLOURS.get(i).copied().unwrap_or([200, 200, 200]);
    egui::Color32::from_rgb(r, g, b)
}

/// An RMS value in degrees as the table and the error plot's header show it.
pub fn format_deg(rad: f64) -> String {
    format!("{:.2}°", rad.to_degrees())
}

/// The section: load button, the reference's summary and the RMSE table.
/// `now`: each filter's total error at the playback position, radians (primary first).
pub fn section(
    ui: &mut egui::Ui,
    track: Option<&ReferenceTrack>,
    now: &[Option<f64>],
    has_recording: bool,
    actions: &mut Vec<Action>,
) {
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new(REFERENCE_HEADING).strong());
        if ui
            .add_enabled(has_recording, egui::Button::new(LOAD_REFERENCE_LABEL))
            .on_hover_text(
                "A true orientation beside the recording, to score the filters: BROAD's \
                 .truth.csv(.gz), an orientation CSV (Time (s),W,X,Y,Z, as imulab fuse writes). \
                 Dropping such a file on the window does the same.",
            )
            .on_disabled_hover_text("Open a recording first")
            .clicked()
        {
            actions.push(Action::LoadReference);
        }
        if track.is_some() && ui.small_button(CLEAR_REFERENCE_LABEL).clicked() {
            actions.push(Action::ClearReference);
        }
    });
    let Some(track) = track else {
        return;
    };
    ui.horizontal(|ui| {
        let (choice, detected) = track.frame_choice();
        let text = |c: FrameChoice| match c {
            FrameChoice::Auto => format!("auto ({})", detected.name().to_uppercase()),
            FrameChoice::Fixed(f) => f.name().to_uppercase(),
        };
        let mut chosen = choice;
        egui::ComboBox::new("reference_frame", "")
            .selected_text(text(choice))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut chosen, FrameChoice::Auto, text(FrameChoice::Auto));
                for f in EarthFrame::ALL {
                    let c = FrameChoice::Fixed(f);
                    ui.selectable_value(&mut chosen, c, text(c));
                }
            })
            .response
            .on_hover_text(
                "The reference's earth frame. The earth frame the reference's quaternions are in (BROAD: ENU; the \
                 simulator and imulab fuse: NED). Auto: from the recording's gravity and field.",
            );
        if chosen != choice {
            actions.push(Action::SetReferenceFrame(chosen));
        }
        ui.add(egui::Label::new(egui::RichText::new(&track.name).weak()).truncate());
    });
    for note in &track.notes {
        ui.colored_label(egui::Color32::from_rgb(230, 160, 40), note);
    }
    rmse_table(ui, track, now);
}

/// Label of the table's row with the total error at the playback position.
pub const NOW_COLUMN: &str = "now";

/// Narrowest column of a filter in the RMSE table, points: "12.34°" in the monospace font, so
/// that three filters and the row names fit the side panel at its default width.
const RMSE_COLUMN_WIDTH: f32 = 46.0;

/// Width of the RMSE table's row names, points ("heading").
const RMSE_ROW_NAME_WIDTH: f32 = 56.0;

/// The RMS errors, one column per filter (its colour and name on top, the name cut to the
/// column with the whole on hover) and one row per component, then the total error now: three
/// compared filters fit the side panel at its default width.
fn rmse_table(ui: &mut egui::Ui, track: &ReferenceTrack, now: &[Option<f64>]) {
    let scope = if track.movement_known() {
        "movement phase"
    } else {
        "whole recording"
    };
    ui.label(
        egui::RichText::new(format!(
            "RMS error, {scope} ({} samples)",
            track.scored_samples()
        ))
        .weak(),
    );
    let scores = track.scores();
    let row_height = ui.text_style_height(&egui::TextStyle::Body);
    // Fewer filters: wider columns, so their names show whole.
    let column_width = ((ui.available_width() - RMSE_ROW_NAME_WIDTH) / scores.len().max(1) as f32
        - 4.0)
        .clamp(RMSE_COLUMN_WIDTH, 120.0);
    egui::Grid::new(RMSE_GRID)
        .num_columns(1 + scores.len())
        .spacing([4.0, 2.0])
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            for (k, score) in scores.iter().enumerate() {
                let label = if score.six_d {
                    format!("{} 6D", score.label)
                } else {
                    score.label.clone()
                };
                let hover = match score.errors {
                    Some(e) if score.six_d => format!(
                        "{label}: {} samples; 6D: a constant heading offset of {:.2}° removed",
                        e.samples,
                        e.heading_offset_rad.to_degrees()
                    ),
                    Some(e) => format!("{label}: {} samples; 9D: no alignment", e.samples),
                    None => label.clone(),
                };
                ui.allocate_ui_with_layout(
                    egui::vec2(column_width, row_height),
                    egui::Layout::left_to_right(egui::Align::Center),
                    |ui| {
                        let (rect, _) =
                            ui.allocate_exact_size(egui::vec2(8.0, 8.0), egui::Sense::hover());
                        ui.painter().rect_filled(rect, 2.0, colour(k));
                        ui.spacing_mut().item_spacing.x = 3.0;
                        ui.add(egui::Label::new(egui::RichText::new(label).strong()).truncate())
                            .on_hover_text(hover);
                    },
                );
            }
            ui.end_row();
            for (c, (name, full)) in ["total", "heading", "incl."]
                .into_iter()
                .zip(COMPONENTS)
                .enumerate()
            {
                ui.label(name).on_hover_text(full);
                for score in scores {
                    let value = score
                        .errors
                        .map(|e| [e.total_rms_rad, e.heading_rms_rad, e.inclination_rms_rad][c]);
                    ui.label(
                        egui::RichText::new(value.map_or_else(|| "–".to_owned(), format_deg))
                            .monospace(),
                    );
                }
                ui.end_row();
            }
            ui.label(egui::RichText::new(NOW_COLUMN).weak())
                .on_hover_text("The total error at the playback position");
            for k in 0..scores.len() {
                let current = now.get(k).copied().flatten();
                ui.label(
                    egui::RichText::new(current.map_or_else(|| "–".to_owned(), format_deg))
                        .monospace()
                        .weak(),
                );
            }
            ui.end_row();
        });
}

/// The error-over-time plot of every filter (one component at a time, picked above the plot),
/// in degrees. Above the signal plots it shares their time axis (the window around the
/// playback position, zoomed and panned with them, see [`TimeAxis`]); on its own it shows the
/// whole recording. The playback position is marked; a click seeks there. `height` is the
/// header's and the plot's together.
pub fn error_plot(
    ui: &mut egui::Ui,
    track: &ReferenceTrack,
    now_secs: f64,
    duration_secs: f64,
    height: f32,
    actions: &mut Vec<Action>,
) {
    let id = egui::Id::unique("reference_error_component");
    let mut component: usize = ui.data_mut(|d| d.get_persisted(id)).unwrap_or(0).min(2);
    let mut axis = TimeAxis::joining(ui.ctx(), now_secs, duration_secs);
    // The title, the component and each filter's RMS wrap onto more rows where the panel is
    // narrow (a phone); the plot takes what the rows leave of `height`.
    let header = ui.horizontal_wrapped(|ui| {
        ui.set_min_height(ui.spacing().interact_size.y);
        ui.label(egui::RichText::new(ERROR_PLOT_TITLE).strong())
            .on_hover_text(if axis.linked() {
                TIME_AXIS_HINT
            } else {
                "The whole recording; a click seeks there"
            });
        for (c, name) in COMPONENTS.iter().enumerate() {
            ui.selectable_value(&mut component, c, *name);
        }
        // Each filter with its RMS error of the component shown (the table has all three).
        for (k, score) in track.scores().iter().enumerate() {
            let rms = score.errors.map(|e| {
                [e.total_rms_rad, e.heading_rms_rad, e.inclination_rms_rad]
                    .get(component)
                    .copied()
                    .unwrap_or(f64::NAN)
            });
            let text = match rms {
                // The table's formatter: the same RMS reads the same in both places.
                Some(v) => format!("{} RMS {}", score.label, format_deg(v)),
                None => score.label.clone(),
            };
            ui.colored_label(colour(k), text);
        }
    });
    let height = height - header.response.rect.height() - ui.spacing().item_spacing.y;
    ui.data_mut(|d| d.insert_persisted(id, component));
    let (t0, t1) = axis.range();
    // On a software rasteriser a min/max pair per 20 pixel columns, as the signal plots draw
    // (each line segment's triangles have a fixed cost there); elsewhere one per 4 columns.
    let columns = if crate::render::software_rasteriser() {
        20
    } else {
        4
    };
    let pairs = (ui.available_width() as usize / columns).max(40);
    let lines: Vec<Vec<[f64; 2]>> = track
        .scores()
        .iter()
        .map(|score| {
            score
                .plot
                .get(component)
                .map(|points| thinned(in_window(points, t0, t1), pairs))
                .unwrap_or_default()
        })
        .collect();
    let hi = lines
        .iter()
        .flatten()
        .map(|p| p[1])
        .filter(|v| v.is_finite())
        .fold(1.0_f64, f64::max);
    let response = axis
        .plot(ERROR_PLOT_TITLE, "°")
        .height(height.max(48.0))
        .show_axes([!axis.linked(), true])
        .show(ui, |plot_ui| {
            plot_ui.set_plot_bounds_y(0.0..=hi * 1.15);
            for (k, (score, points)) in track.scores().iter().zip(lines).enumerate() {
                plot_ui.line(plots::line(score.label.clone(), points, colour(k)));
            }
            axis.bounds(plot_ui);
        });
    if let Some(x) = axis.after(ui.ctx(), &response) {
        actions.push(Action::Seek(x));
    }
}

/// The points of `points` (time order) within `t0..=t1`, and one either side so the line
/// reaches the plot's edges.
fn in_window(points: &[[f64; 2]], t0: f64, t1: f64) -> &[[f64; 2]] {
    let i0 = points.partition_point(|p| p[0] < t0).saturating_sub(1);
    let i1 = (points.partition_point(|p| p[0] <= t1) + 1).min(points.len());
    points.get(i0..i1).unwrap_or_default()
}

/// `points` (time order) as at most `pairs` min/max pairs: runs of consecutive points, each
/// drawn as its lowest and highest point in time order, so the peaks stay.
fn thinned(points: &[[f64; 2]], pairs: usize) -> Vec<[f64; 2]> {
    if points.len() <= pairs.saturating_mul(2) {
        return points.to_vec();
    }
    let run = points.len().div_ceil(pairs.max(1));
    let mut out = Vec::with_capacity(2 * pairs);
    for chunk in points.chunks(run) {
        let mut bucket = MinMax::default();
        for p in chunk {
            bucket.add(*p);
        }
        bucket.emit(&mut out);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::thinned;

    #[test]
    fn thinning_keeps_every_peak_in_time_order() {
        // 600 points of a sawtooth with one spike; 30 pairs asked.
        let points: Vec<[f64; 2]> = (0..600)
            .map(|i| {
                let t = f64::from(i) * 0.1;
                let y = if i == 417 {
                    9.0
                } else {
                    f64::from(i % 40) * 0.01
                };
                [t, y]
            })
            .collect();
        let thin = thinned(&points, 30);
        assert!(thin.len() <= 60, "{} points", thin.len());
        assert!(thin.windows(2).all(|w| w[0][0] <= w[1][0]), "time order");
        let highest = thin.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max);
        let lowest = thin.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
        assert!(
            (highest - 9.0).abs() < 1e-12,
            "the spike survives: {highest}"
        );
        assert!(lowest.abs() < 1e-12, "the troughs survive: {lowest}");
        // Few points are drawn as they are.
        assert_eq!(thinned(&points[..50], 30), points[..50].to_vec());
        assert_eq!(thinned(&[], 30), Vec::<[f64; 2]>::new());
    }
}
