//! The bottom playback bar: play/pause, scrub slider with time readout, speed, loop; while a
//! live source is shown, what the source is doing instead (the recording holds still behind
//! it); and a short notice, for a few seconds, of where a saved file went.

use crate::format::clock_text;
use crate::playback::{LiveShown, Notice, Playback};

/// Label of the play button (paused state).
pub const PLAY_LABEL: &str = "Play";
/// Label of the pause button (playing state).
pub const PAUSE_LABEL: &str = "Pause";
/// Accessible label of the scrub slider.
pub const POSITION_LABEL: &str = "Position";
/// Accessible label of the speed slider.
pub const SPEED_LABEL: &str = "Speed";

/// The bar's first words while a live source whose bytes flow is shown.
pub const LIVE_STREAMING: &str = "LIVE · streaming";
/// The bar's first words while a disconnected live source is shown (its samples stay).
pub const LIVE_STOPPED: &str = "LIVE · stopped";

/// Draw the playback controls for a recording of `duration_secs` (`None`: nothing loaded), or
/// the live source that replaces it.
pub fn ui(ui: &mut egui::Ui, playback: &mut Playback, duration_secs: Option<f64>) {
    if let Some(notice) = &playback.notice {
        notice_ui(ui, notice);
    }
    if let Some(live) = &playback.live {
        live_ui(ui, live);
        return;
    }
    let enabled = duration_secs.is_some();
    let duration_secs = duration_secs.unwrap_or(0.0);
    if two_rows(ui.ctx()) {
        ui.add_enabled_ui(enabled, |ui| {
            ui.vertical(|ui| {
                ui.horizontal(|ui| {
                    buttons_ui(ui, playback, duration_secs);
                    time_ui(ui, playback, duration_secs);
                });
                ui.horizontal(|ui| {
                    // The speed control's own width (slider, value, label) beside the scrub.
                    position_ui(ui, playback, duration_secs, PHONE_SPEED_WIDTH);
                    speed_ui(ui, playback);
                });
            });
        });
        return;
    }
    ui.add_enabled_ui(enabled, |ui| {
        ui.horizontal_centered(|ui| {
            buttons_ui(ui, playback, duration_secs);
            ui.separator();
            // Fixed room for the time readout and the speed control; the scrub slider takes
            // the rest.
            position_ui(ui, playback, duration_secs, 450.0);
            time_ui(ui, playback, duration_secs);
            ui.separator();
            speed_ui(ui, playback);
        });
    });
}

/// The speed slider's width, points (narrower on a phone, where the scrub shares its row).
const SPEED_SLIDER_WIDTH: f32 = 110.0;
const PHONE_SPEED_SLIDER_WIDTH: f32 = 70.0;

/// The room the speed control takes on a phone (its slider, value and label), points: room for
/// the widest value, "10.00×".
const PHONE_SPEED_WIDTH: f32 = PHONE_SPEED_SLIDER_WIDTH + 126.0;

/// Whether the bar is two rows (the buttons and time above the scrub and speed): on a phone,
/// where one row of them is about 700 points wide.
fn two_rows(ctx: &egui::Context) -> bool {
    crate::screen::ScreenClass::of(ctx).is_phone()
}

/// The height the bar needs (its rows of controls and the panel's margins), points.
pub fn height(ui: &egui::Ui) -> f32 {
    let row = ui.spacing().interact_size.y;
    let rows = if two_rows(ui.ctx()) {
        2.0 * row + ui.spacing().item_spacing.y
    } else {
        row
    };
    (rows + 16.0).max(40.0)
}

/// Start, play/pause and loop.
fn buttons_ui(ui: &mut egui::Ui, playback: &mut Playback, duration_secs: f64) {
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
}

/// The position label and the scrub slider, which takes the row's width less `reserved`.
fn position_ui(ui: &mut egui::Ui, playback: &mut Playback, duration_secs: f64, reserved: f32) {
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
}

/// The time readout, position / duration.
fn time_ui(ui: &mut egui::Ui, playback: &Playback, duration_secs: f64) {
    ui.label(
        egui::RichText::new(format!(
            "{} / {}",
            clock_text(playback.time_secs),
            clock_text(duration_secs)
        ))
        .monospace(),
    );
}

/// Id of the notice's area (above the bar, over whatever is there).
pub const NOTICE_AREA: &str = "playback_notice";

/// The notice, for [`Notice::SHOWN_SECS`] after it was posted: a line just above the bar, over
/// the panels (it takes no room from them).
fn notice_ui(ui: &egui::Ui, notice: &Notice) {
    let now = ui.input(|i| i.time);
    let age = now - notice.posted_at_secs;
    if !(0.0..Notice::SHOWN_SECS).contains(&age) {
        return;
    }
    // Gone on time even when nothing else repaints.
    ui.ctx()
        .request_repaint_after_secs((Notice::SHOWN_SECS - age) as f32);
    let bar = ui.max_rect();
    egui::Area::new(egui::Id::unique(NOTICE_AREA))
        .order(egui::Order::Foreground)
        .interactable(false)
        .pivot(egui::Align2::LEFT_BOTTOM)
        .fixed_pos(bar.left_top() + egui::vec2(8.0, -6.0))
        .show(ui.ctx(), |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_max_width((bar.width() - 32.0).max(120.0));
                let text = egui::RichText::new(&notice.text);
                if notice.failed {
                    ui.colored_label(ui.visuals().error_fg_color, text);
                } else {
                    ui.label(text);
                }
            });
        });
}

/// The bar while live: what the source does, its rate and samples, and the recording state.
fn live_ui(ui: &mut egui::Ui, live: &LiveShown) {
    if two_rows(ui.ctx()) {
        // On a phone: the state and the samples, then the recording, each on its own row
        // (separators in a wrapping row would take the bar's whole height).
        ui.vertical(|ui| {
            ui.horizontal(|ui| {
                state_ui(ui, live);
                samples_ui(ui, live);
            });
            ui.horizontal(|ui| recording_ui(ui, live));
        });
        return;
    }
    ui.horizontal_centered(|ui| {
        state_ui(ui, live);
        ui.separator();
        samples_ui(ui, live);
        ui.separator();
        recording_ui(ui, live);
        ui.separator();
        ui.add(
            egui::Label::new(egui::RichText::new(if live.connected {
                "The recording is paused behind the live source (Close live shows it again)."
            } else {
                "Disconnected: Reconnect, or Close live to show the recording again."
            }))
            .truncate(),
        );
    });
}

/// Red [`LIVE_STREAMING`] while the bytes flow, grey [`LIVE_STOPPED`] after a disconnect.
fn state_ui(ui: &mut egui::Ui, live: &LiveShown) {
    let (colour, word) = if live.connected {
        (LIVE_RED, LIVE_STREAMING)
    } else {
        (ui.visuals().weak_text_color(), LIVE_STOPPED)
    };
    ui.colored_label(colour, egui::RichText::new(word).strong())
        .on_hover_text(&live.state);
}

/// The samples received and their rate.
fn samples_ui(ui: &mut egui::Ui, live: &LiveShown) {
    let rate = live
        .rate_hz
        .map_or_else(|| "– Hz".to_owned(), |r| format!("{r:.0} Hz"));
    ui.label(egui::RichText::new(format!("{} samples · {rate}", live.samples)).monospace());
}

/// Whether the live samples are being recorded, and how many so far.
fn recording_ui(ui: &mut egui::Ui, live: &LiveShown) {
    match live.recording_samples {
        Some(n) => {
            ui.colored_label(LIVE_RED, format!("REC {n} samples"));
        }
        None => {
            ui.weak("not recording");
        }
    }
}

/// The red of the live state and of a running recording.
const LIVE_RED: egui::Color32 = egui::Color32::from_rgb(220, 60, 60);

fn speed_ui(ui: &mut egui::Ui, playback: &mut Playback) {
    ui.spacing_mut().slider_width = if two_rows(ui.ctx()) {
        PHONE_SPEED_SLIDER_WIDTH
    } else {
        SPEED_SLIDER_WIDTH
    };
    let mut speed = playback.speed;
    let response = ui
        .add(
            egui::Slider::new(&mut speed, Playback::MIN_SPEED..=Playback::MAX_SPEED)
                .logarithmic(true)
                .custom_formatter(|v, _| crate::format::speed_text(v))
                .custom_parser(crate::format::parse_speed)
                .text(SPEED_LABEL),
        )
        .on_hover_text("Playback speed, 0.1× to 10× (double-click: 1×)");
    if response.double_clicked() {
        speed = 1.0;
    }
    playback.set_speed(speed);
}
