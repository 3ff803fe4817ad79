//! The layout of a frame: the top bar, banner and strips, the playback bar, the live bars, and
//! the mode in the centre (the Orientation mode's panels here; the Calibrate and Learn modes lay
//! out their own).

use crate::panels::{self, Action};
use crate::settings::Mode;
use crate::{convert, demo};

use super::ImulabApp;
use super::filters_input::filters_input;

impl ImulabApp {
    pub(super) fn layout(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let file_name = self.live.as_ref().map_or_else(
            || self.recording.as_ref().map(|s| s.name.clone()),
            |live| Some(format!("live: {}", live.source().name())),
        );
        panels::top_bar::ui(
            ui,
            &mut self.settings,
            &mut self.device_view,
            &mut self.cloud_view,
            &mut self.show_about,
            &panels::top_bar::TopBarInfo {
                file_name: file_name.as_deref(),
                model_name: self.model.as_ref().map(|m| m.name.as_str()),
                has_demo: demo::has_demo(),
                live_connected: self
                    .live
                    .as_ref()
                    .is_some_and(crate::live::LiveSession::is_connected),
                can_save_session: self.recording.is_some() || self.live.is_some(),
            },
            actions,
        );
        if let Some(message) = &self.error {
            panels::banner::ui(ui, message, actions);
        }
        self.loading_strip(ui);

        let duration = self.recording.as_ref().map(|s| s.duration_secs);
        egui::Panel::bottom("playback_bar")
            .exact_size(40.0)
            .show(ui, |ui| {
                panels::playback_bar::ui(ui, &mut self.playback, duration);
            });
        if let Some(live) = &mut self.live {
            live.status_bar(ui, actions);
            if live.show_console {
                live.console_panel(ui, actions);
            }
        }

        match self.settings.mode {
            Mode::View => self.view_mode(ui, actions),
            Mode::Calibrate => {
                if self.live.is_some() {
                    if self.live_snapshot.is_none() {
                        self.take_live_snapshot();
                    }
                    self.live_snapshot_strip(ui, actions);
                }
                let (recording, time_secs) = match (&self.live, &self.live_snapshot) {
                    (Some(_), Some(snapshot)) => {
                        (Some(&snapshot.recording), snapshot.recording.duration_secs)
                    }
                    _ => (self.recording.as_ref(), self.playback.time_secs),
                };
                self.calibrate
                    .set_local_field(self.settings.field.local_field().ok());
                let mut ctx = crate::calibrate::CalibrateContext {
                    recording,
                    playback_time_secs: time_secs,
                    earth_from_body: self.current_earth_from_body(),
                    source: crate::calibrate::CalibrateSource::of_live(self.live.as_ref()),
                    actions,
                };
                self.calibrate.ui(ui, &mut ctx);
            }
            Mode::Learn => {
                self.learn
                    .set_local_field(self.settings.field.local_field().ok());
                let mut ctx = crate::learn::LearnContext {
                    recorded_earth_from_body: self
                        .recording
                        .as_ref()
                        .map(|_| self.current_earth_from_body()),
                    actions,
                };
                self.learn.ui(ui, &mut ctx);
            }
        }

        panels::top_bar::about_window(ui.ctx(), &mut self.show_about);
        drop_overlay(ui.ctx());
    }

    /// The View mode: plots, readouts, the point cloud and info, the device in the centre.
    fn view_mode(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        // While live, the live session overrides the device, readouts and cloud (no plots).
        if self.settings.show_plots
            && self.live.is_none()
            && let Some(recording) = &self.recording
        {
            // The panel's height is a persisted setting, changed by dragging its top edge
            // (egui sizes a bottom panel by its content, which here fills whatever it gets).
            let max_height = (ui.available_height() - 200.0).max(120.0);
            let height = self.settings.plots_height.clamp(120.0, max_height);
            egui::Panel::bottom("plots")
                .resizable(false)
                .exact_size(height)
                .show(ui, |ui| {
                    let handle = ui.allocate_rect(
                        egui::Rect::from_min_size(
                            ui.max_rect().min - egui::vec2(0.0, 6.0),
                            egui::vec2(ui.max_rect().width(), 8.0),
                        ),
                        egui::Sense::drag(),
                    );
                    let handle = handle.on_hover_cursor(egui::CursorIcon::ResizeVertical);
                    if handle.dragged() {
                        self.settings.plots_height =
                            (height - handle.drag_delta().y).clamp(120.0, max_height);
                    }
                    if let Some(track) = &recording.reference {
                        // 30 % of the panel above the signals (which take the rest).
                        let h = (ui.available_height() * 0.3).max(60.0);
                        panels::reference::error_plot(
                            ui,
                            track,
                            self.playback.time_secs,
                            recording.duration_secs,
                            h - ui.spacing().interact_size.y,
                            actions,
                        );
                    }
                    panels::plots::ui(
                        ui,
                        recording,
                        self.playback.time_secs,
                        self.settings.plot_window_secs,
                        self.settings.plot_grid,
                        actions,
                    );
                });
        }

        let q = self.live.as_ref().map_or_else(
            || self.current_earth_from_body(),
            crate::live::LiveSession::earth_from_body,
        );
        if self.settings.show_readouts {
            let input = if let Some(live) = &self.live {
                live.readout_input()
            } else {
                self.recording_readouts()
            };
            let filters_input = filters_input(
                self.recording.as_ref(),
                self.live.as_ref(),
                self.playback.time_secs,
                self.settings.plot_window_secs,
            );
            let filters = &mut self.settings.filters;
            let (field, field_panel) = (&mut self.settings.field, &mut self.field_panel);
            // While live the readouts show the live stream: no reference.
            let recording = self.recording.as_ref().filter(|_| self.live.is_none());
            let plot_in_side = !self.settings.show_plots;
            let now_secs = self.playback.time_secs;
            let panel = egui::Panel::left("readouts")
                .resizable(true)
                .default_size(self.settings.readouts_width)
                .min_size(200.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        panels::filters::ui(ui, filters, &filters_input);
                        crate::field::panel::ui(ui, field, field_panel);
                        let track = recording.and_then(|s| s.reference.as_ref());
                        let now: Vec<Option<f64>> = match (recording, track) {
                            (Some(s), Some(t)) => (0..t.scores().len())
                                .map(|k| {
                                    t.error_at(&s.orientation, k, s.index_at(now_secs))
                                        .map(|e| e.total_rad)
                                })
                                .collect(),
                            _ => Vec::new(),
                        };
                        panels::reference::section(ui, track, &now, recording.is_some(), actions);
                        if plot_in_side && let (Some(s), Some(track)) = (recording, track) {
                            panels::reference::error_plot(
                                ui,
                                track,
                                now_secs,
                                s.duration_secs,
                                90.0,
                                actions,
                            );
                        }
                        ui.separator();
                        panels::readouts::ui_with_heading(ui, &input, &field.heading());
                    });
                });
            self.settings.readouts_width = panel.response.rect.width();
        }

        if self.settings.show_point_cloud || self.settings.show_info {
            let panel = egui::Panel::right("side_right")
                .resizable(true)
                .default_size(self.settings.right_width)
                .min_size(220.0)
                .show(ui, |ui| {
                    if self.settings.show_info {
                        // A third of the side at most by default: the cloud above needs room.
                        let info_height = (ui.available_height() * 0.35).clamp(120.0, 250.0);
                        egui::Panel::bottom("info")
                            .resizable(true)
                            .default_size(info_height)
                            .show(ui, |ui| {
                                egui::ScrollArea::vertical().show(ui, |ui| {
                                    panels::info::ui(ui, self.recording.as_ref());
                                });
                            });
                    }
                    if self.settings.show_point_cloud {
                        let (cloud, highlight) = match (&self.live, &self.recording) {
                            (Some(live), _) => (
                                &live.cloud,
                                live.mag_ut().as_ref().map(convert::vec_to_glam),
                            ),
                            (None, Some(s)) => (
                                &s.cloud,
                                s.mag_at(self.playback.time_secs)
                                    .as_ref()
                                    .map(convert::vec_to_glam),
                            ),
                            (None, None) => (&self.empty_cloud, None),
                        };
                        panels::point_cloud::ui(ui, &mut self.cloud_view, cloud, highlight);
                    }
                });
            self.settings.right_width = panel.response.rect.width();
        }

        let ghosts: Vec<glam::Quat> = match (&self.live, &self.recording) {
            (Some(live), _) => live.ghosts().iter().map(convert::quat_to_glam).collect(),
            (None, Some(s)) => s
                .ghosts_at(self.playback.time_secs)
                .iter()
                .map(|q| glam::Quat::from_xyzw(q.i, q.j, q.k, q.w))
                .collect(),
            (None, None) => Vec::new(),
        };
        self.device_view.set_ghosts(
            ghosts
                .into_iter()
                .zip(crate::orientation::FILTER_COLOURS.iter().skip(1))
                .map(|(q, c)| (q, *c))
                .collect(),
        );
        let empty = self.recording.is_none() && self.loading.is_none() && self.live.is_none();
        egui::CentralPanel::default()
            .frame(egui::Frame::new())
            .show(ui, |ui| {
                panels::scene::ui(
                    ui,
                    &mut self.device_view,
                    convert::quat_to_glam(&q),
                    empty,
                    demo::has_demo(),
                    actions,
                );
            });
    }

    /// What the readouts show for the loaded recording at the playback position.
    fn recording_readouts(&self) -> panels::readouts::ReadoutInput {
        panels::readouts::ReadoutInput {
            earth_from_body: self.current_earth_from_body(),
            sample_index: self
                .recording
                .as_ref()
                .map(|s| s.index_at(self.playback.time_secs)),
            has_gyro: self
                .recording
                .as_ref()
                .is_none_or(|s| s.orientation.has_gyro()),
            filter_fraction: self
                .recording
                .as_ref()
                .map_or(1.0, |s| s.orientation.fraction()),
            sample: self.recording.as_ref().and_then(|s| {
                s.samples()
                    .get(s.index_at(self.playback.time_secs))
                    .copied()
            }),
            mag_ut: self
                .recording
                .as_ref()
                .and_then(|s| s.mag_at(self.playback.time_secs)),
        }
    }
}

/// While files are dragged over the window, say what dropping does.
fn drop_overlay(ctx: &egui::Context) {
    let hovering = ctx.input(|i| i.raw.hovered_files.len());
    if hovering == 0 {
        return;
    }
    let rect = ctx.content_rect();
    let painter = ctx.layer_painter(egui::LayerId::new(
        egui::Order::Foreground,
        egui::Id::unique("drop_overlay"),
    ));
    painter.rect_filled(rect, 0.0, egui::Color32::from_black_alpha(170));
    painter.text(
        rect.center(),
        egui::Align2::CENTER_CENTER,
        "Drop to open the recording (or a reference orientation for it)",
        egui::FontId::proportional(26.0),
        egui::Color32::WHITE,
    );
}
