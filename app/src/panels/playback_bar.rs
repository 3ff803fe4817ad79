//! The bottom playback bar: play/pause, scrub slider with time readout, speed, loop.

use super::format_time;
use crate::playback::Playback;

/// Label of the play button (paused state).
pub const PLAY_LABEL: &str = "Play";
/// Label of the pause button (playing state).
pub const PAUSE_LABEL: &str = "Pause";
/// Accessible label of the scrub slider.
pub const POSITION_LABEL: &str = "Position";
/// Accessible label of the speed slider.
pub const SPEED_LABEL: &str = "Speed";

/// Draw the playback controls for a recording of `duration_secs` (`None`: nothing loaded).
pub fn ui(ui: &mut egui::Ui, playback: &mut Playback, duration_secs: Option<f64>) {
    let enabled = duration_secs.is_some();
    let duration_secs = duration_secs.unwrap_or(0.0);
    ui.add_enabled_ui(enabled, |ui| {
        ui.horizontal_centered(|ui| {
            if ui
                .button("Start")
                .on_hover_text("Back to the start (Home)")
                .clicked()
            {
                playback.seek(0.0, duration_secs);
            }
            let label = if playback.playing {
                PAUSE_LABEL
            } else {
                PLAY_LABEL
            };
            if ui
                .add(egui::Button::new(label).min_size(egui::vec2(64.0, 0.0)))
                .on_hover_text("Play / pause (Space)")
                .clicked()
            {
                playback.toggle(duration_secs);
            }
            ui.toggle_value(&mut playback.looping, "Loop")
                .on_hover_text("Start again at the end");
            ui.separator();

            // Fixed room for the position label, the time readout and the speed control;
            // the scrub slider takes the rest.
            let reserved = 450.0;
            let label_id = ui
                .label(egui::RichText::new(POSITION_LABEL).small().weak())
                .id;
            ui.spacing_mut().slider_width = (ui.available_width() - reserved).max(60.0);
            let mut t = playback.time_secs;
            let slider = ui
                .add(
                    egui::Slider::new(&mut t, 0.0..=duration_secs.max(1e-6))
                        .show_value(false)
                        .smart_aim(false),
                )
                .labelled_by(label_id);
            if slider.changed() {
                playback.seek(t, duration_secs);
            }
            ui.label(
                egui::RichText::new(format!(
                    "{} / {}",
                    format_time(playback.time_secs),
                    format_time(duration_secs)
                ))
                .monospace(),
            );
            ui.separator();
            speed_ui(ui, playback);
        });
    });
}

fn speed_ui(ui: &mut egui::Ui, playback: &mut Playback) {
    ui.spacing_mut().slider_width = 110.0;
    let mut speed = playback.speed;
    let response = ui
        .add(
            egui::Slider::new(&mut speed, Playback::MIN_SPEED..=Playback::MAX_SPEED)
                .logarithmic(true)
                .max_decimals(2)
                .suffix("×")
                .text(SPEED_LABEL),
        )
        .on_hover_text("Playback speed, 0.1× to 10× (double-click: 1×)");
    if response.double_clicked() {
        speed = 1.0;
    }
    playback.set_speed(speed);
}
