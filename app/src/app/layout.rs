//! The layout of a frame: the top bar, banner and strips, the playback bar, the live bars, and
//! the mode in the centre (the Orientation mode's panels here; the Calibrate and Learn modes lay
//! out their own).
//!
//! The Orientation mode follows the [`ScreenClass`]: on a desktop the readouts on the left, the
//! point cloud and the recording's info on the right, the plots below and the 3D view in the
//! centre; on a tablet one side column (the info folded into it) and the cloud below the 3D view;
//! on a phone one column, a row of tabs choosing what fills it.

use crate::panels::{self, Action};
use crate::render::PointCloud;
use crate::screen::ScreenClass;
use crate::settings::Mode;
use crate::{convert, demo};
use imulab_core::calibration::MagCalibration;
use nalgebra::UnitQuaternion;

use super::ImulabApp;
use super::filters_input::filters_input;

/// What fills the Orientation mode's one column on a phone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PhoneTab {
    /// The 3D device view.
    #[default]
    View,
    /// The orientation readouts.
    Readouts,
    /// The filters and the reference.
    Filters,
    /// The signal plots.
    Plots,
    /// The magnetometer point cloud.
    Cloud,
    /// The recording's info.
    Info,
}

impl PhoneTab {
    /// Every tab, in the order of the tab row.
    pub const ALL: [Self; 6] = [
        Self::View,
        Self::Readouts,
        Self::Filters,
        Self::Plots,
        Self::Cloud,
        Self::Info,
    ];

    /// The tab's label.
    pub fn label(self) -> &'static str {
        match self {
            Self::View => "3D view",
            Self::Readouts => "Readouts",
            Self::Filters => "Filters",
            Self::Plots => "Plots",
            Self::Cloud => "Cloud",
            Self::Info => "Info",
        }
    }
}

/// The share of the left column the filters and the reference may take before they scroll, so
/// that the orientation readout below them stays in view however many filters are compared.
const FILTERS_SHARE: f32 = 0.55;

/// The height (points) the readouts below the filters keep in a short left column (a laptop's
/// with the plots below it): their heading, the frame's line and the three Euler angles, so the
/// filters scroll sooner rather than push the pitch and roll below the fold.
const READOUTS_ROOM: f32 = 190.0;

/// The least height (points) of the filters above the readouts: the picker and its first rows.
const FILTERS_MIN: f32 = 100.0;

/// The most of the window's width a side panel may take (a persisted width from a wider window
/// is clamped to it, and content wider than it is cut rather than pushing the panel wider).
const SIDE_SHARE: f32 = 0.3;

/// The strip a panel took from `before`, the room left in a `Ui` before it was drawn, given the
/// room left after it.
fn taken(before: egui::Rect, after: egui::Rect) -> Option<egui::Rect> {
    let mut r = before;
    if after.min.y > before.min.y + 0.5 {
        r.max.y = after.min.y;
    } else if after.max.y < before.max.y - 0.5 {
        r.min.y = after.max.y;
    } else if after.min.x > before.min.x + 0.5 {
        r.max.x = after.min.x;
    } else if after.max.x < before.max.x - 0.5 {
        r.min.x = after.max.x;
    } else {
        return None;
    }
    Some(r)
}

impl ImulabApp {
    /// Draw `add` into `ui` and note the strip it took as the panel `name` (layout report).
    fn noted(
        &mut self,
        ui: &mut egui::Ui,
        name: &'static str,
        add: impl FnOnce(&mut Self, &mut egui::Ui),
    ) {
        let before = ui.available_rect_before_wrap();
        add(self, ui);
        if let Some(rect) = taken(before, ui.available_rect_before_wrap()) {
            self.panel_rects.push((name, rect));
        }
    }

    pub(super) fn layout(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        self.panel_rects.clear();
        self.field_cache
            .refresh(&self.settings.field, ui.input(|i| i.time));
        let file_name = self.live.as_ref().map_or_else(
            || self.recording.as_ref().map(|s| s.name.clone()),
            |live| Some(format!("live: {}", live.source().name())),
        );
        let bar = panels::top_bar::TopBar {
            settings: &mut self.settings,
            device_view: &mut self.device_view,
            cloud_view: &mut self.cloud_view,
            show_about: &mut self.show_about,
            info: panels::top_bar::TopBarInfo {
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
        };
        let top_bar = panels::top_bar::ui(ui, bar);
        self.panel_rects.push(("top_bar", top_bar));
        if let Some(message) = &self.error {
            let rect = panels::banner::ui(ui, message, actions);
            self.panel_rects.push(("error_banner", rect));
        }
        self.noted(ui, "loading", |app, ui| app.loading_strip(ui));

        let duration = self.recording.as_ref().map(|s| s.duration_secs);
        // Room for its rows of controls, taller where they are tap targets.
        let bar_height = panels::playback_bar::height(ui);
        let bar = egui::Panel::bottom("playback_bar")
            .exact_size(bar_height)
            .show(ui, |ui| {
                panels::playback_bar::ui(ui, &mut self.playback, duration);
            });
        self.panel_rects.push(("playback_bar", bar.response.rect));
        if self.live.is_some() {
            self.noted(ui, "live_status", |app, ui| {
                if let Some(live) = &mut app.live {
                    live.status_bar(ui, actions);
                }
            });
            self.noted(ui, "live_console", |app, ui| {
                if let Some(live) = &mut app.live
                    && live.show_console
                {
                    live.console_panel(ui, actions);
                }
            });
        }

        match self.settings.mode {
            Mode::View => self.view_mode(ui, actions),
            Mode::Calibrate => {
                let pages = egui::Panel::top("calibrate_pages").show(ui, |ui| {
                    crate::guided::page_switch_ui(ui, &mut self.guided.active);
                });
                self.panel_rects
                    .push(("calibrate_pages", pages.response.rect));
                if self.guided.active {
                    self.guided_page(ui, actions);
                    self.finish_layout(ui);
                    return;
                }
                if self.live.is_some() {
                    if self.live_snapshot.is_none() {
                        self.take_live_snapshot();
                    }
                    self.noted(ui, "live_snapshot_strip", |app, ui| {
                        app.live_snapshot_strip(ui, actions);
                    });
                }
                let (recording, time_secs) = match (&self.live, &self.live_snapshot) {
                    (Some(_), Some(snapshot)) => {
                        (Some(&snapshot.recording), snapshot.recording.duration_secs)
                    }
                    _ => (self.recording.as_ref(), self.playback.time_secs),
                };
                self.panel_rects
                    .push(("calibrate", ui.available_rect_before_wrap()));
                self.calibrate
                    .set_local_field(self.field_cache.local_field().ok().cloned());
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
                self.panel_rects
                    .push(("learn", ui.available_rect_before_wrap()));
                self.learn
                    .set_local_field(self.field_cache.local_field().ok().cloned());
                // In the readouts' earth frame (true north when they are), so that following
                // the recording shows the yaw the Orientation mode's readouts show.
                let recorded = self
                    .recording
                    .as_ref()
                    .map(|_| self.shown_heading().apply(&self.current_earth_from_body()));
                let mut ctx = crate::learn::LearnContext {
                    recorded_earth_from_body: recorded,
                    actions,
                };
                self.learn.ui(ui, &mut ctx);
            }
        }

        self.finish_layout(ui);
    }

    /// The windows above every mode.
    fn finish_layout(&mut self, ui: &egui::Ui) {
        panels::top_bar::about_window(ui.ctx(), &mut self.show_about);
        drop_overlay(ui.ctx());
    }

    /// The Calibrate mode's guided gyro and accelerometer page, on the live samples as they
    /// arrive or on the loaded recording up to the playback position.
    fn guided_page(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        use crate::guided::{GuidedContext, GuidedInput};
        self.panel_rects
            .push(("calibrate", ui.available_rect_before_wrap()));
        let earth_from_body = match &self.live {
            Some(live) => live.earth_from_body(),
            None => self.current_earth_from_body(),
        };
        let (input, in_force) = match (&self.live, &self.recording) {
            (Some(live), _) => (GuidedInput::Live(live.pipeline()), live.imu_correction()),
            (None, Some(r)) => {
                let end = (r.index_at(self.playback.time_secs) + 1).min(r.samples().len());
                (
                    GuidedInput::Recording(r.samples().get(..end).unwrap_or_default()),
                    r.imu_correction.as_ref(),
                )
            }
            (None, None) => (GuidedInput::Nothing, None),
        };
        let mut ctx = GuidedContext {
            input,
            earth_from_body,
            device_view: &mut self.device_view,
            in_force,
            source: crate::calibrate::CalibrateSource::of_live(self.live.as_ref()),
            sim: self.live.as_ref().and_then(|l| l.source().as_sim()),
            actions,
        };
        self.guided.ui(ui, &mut ctx);
    }

    /// The Orientation mode, laid out for the screen.
    fn view_mode(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        self.set_ghosts();
        let screen = ScreenClass::of(ui.ctx());
        if screen.is_phone() {
            self.phone_view_mode(ui, actions);
            return;
        }
        if self.has_plots() && self.settings.show_plots {
            self.plots_panel(ui, actions);
        }
        let width = ui.available_width();
        let tablet = screen == ScreenClass::Tablet;
        // A tablet has one side column, which may take more of the width.
        let share = if tablet { 1.4 * SIDE_SHARE } else { SIDE_SHARE };
        let side_max = (width * share).max(230.0);
        if self.settings.show_readouts || (tablet && self.settings.show_info) {
            // On a tablet the info joins this column (the cloud goes below the 3D view).
            let with_info = tablet && self.settings.show_info;
            let panel = egui::Panel::left("readouts")
                .resizable(true)
                .default_size(self.settings.readouts_width.clamp(200.0, side_max))
                .size_range(200.0..=side_max)
                .show(ui, |ui| self.left_column(ui, with_info, actions));
            self.settings.readouts_width = panel.response.rect.width();
            self.panel_rects.push(("readouts", panel.response.rect));
        }
        if !tablet && (self.settings.show_point_cloud || self.settings.show_info) {
            let panel = egui::Panel::right("side_right")
                .resizable(true)
                .default_size(self.settings.right_width.clamp(220.0, side_max))
                .size_range(220.0..=side_max)
                .show(ui, |ui| {
                    if self.settings.show_info {
                        // A third of the side at most by default: the cloud above needs room.
                        let info_height = (ui.available_height() * 0.35).clamp(120.0, 250.0);
                        let info = egui::Panel::bottom("info")
                            .resizable(true)
                            .default_size(info_height)
                            .size_range(80.0..=(ui.available_height() - 120.0).max(80.0))
                            .show(ui, |ui| {
                                egui::ScrollArea::vertical().show(ui, |ui| {
                                    panels::info::ui(ui, self.recording.as_ref());
                                });
                            });
                        self.panel_rects.push(("info", info.response.rect));
                    }
                    if self.settings.show_point_cloud {
                        self.cloud(ui);
                    }
                });
            self.settings.right_width = panel.response.rect.width();
            self.panel_rects.push(("side_right", panel.response.rect));
        }
        let central = egui::CentralPanel::default()
            .frame(egui::Frame::new())
            .show(ui, |ui| {
                if tablet && self.settings.show_point_cloud {
                    let height = (ui.available_height() * 0.45).max(120.0);
                    let cloud = egui::Panel::bottom("cloud_below")
                        .exact_size(height)
                        .show(ui, |ui| self.cloud(ui));
                    self.panel_rects.push(("cloud_below", cloud.response.rect));
                }
                self.scene(ui, actions);
            });
        self.panel_rects.push(("central", central.response.rect));
    }

    /// The Orientation mode on a phone: a row of tabs, and what the tab shows below it.
    fn phone_view_mode(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let tabs = egui::Panel::top("phone_tabs").show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                for tab in PhoneTab::ALL {
                    ui.selectable_value(&mut self.phone_tab, tab, tab.label());
                }
            });
        });
        self.panel_rects.push(("phone_tabs", tabs.response.rect));
        let frame = if self.phone_tab == PhoneTab::View {
            egui::Frame::new()
        } else {
            egui::Frame::central_panel(ui.style())
        };
        let central = egui::CentralPanel::default().frame(frame).show(ui, |ui| {
            match self.phone_tab {
                PhoneTab::View => self.scene(ui, actions),
                PhoneTab::Readouts => {
                    panels::page_scroll(ui, ("phone", PhoneTab::Readouts))
                        .auto_shrink(false)
                        .show(ui, |ui| self.readouts(ui));
                }
                PhoneTab::Filters => {
                    panels::page_scroll(ui, ("phone", PhoneTab::Filters))
                        .auto_shrink(false)
                        // The error against the reference is in the Plots tab.
                        .show(ui, |ui| self.filters_and_reference(ui, false, actions));
                }
                PhoneTab::Plots if self.has_plots() => self.plots(ui, actions),
                PhoneTab::Plots => {
                    ui.weak("Plots show a loaded recording (not the live stream).");
                }
                PhoneTab::Cloud => self.cloud(ui),
                PhoneTab::Info => {
                    panels::page_scroll(ui, ("phone", PhoneTab::Info))
                        .auto_shrink(false)
                        .show(ui, |ui| panels::info::ui(ui, self.recording.as_ref()));
                }
            }
        });
        self.panel_rects.push(("central", central.response.rect));
    }

    /// Whether there are signal plots to draw (a recording, not the live stream).
    fn has_plots(&self) -> bool {
        self.live.is_none() && self.recording.is_some()
    }

    /// The plots along the bottom, as high as the persisted setting (dragged at its top edge).
    fn plots_panel(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        // egui sizes a bottom panel by its content, which here fills whatever it gets: the
        // height is the app's own setting, changed by dragging the panel's top edge.
        let max_height = (ui.available_height() - 200.0).max(120.0);
        // Never lower than each plot needs to be read (a persisted or default height from a
        // recording with fewer plots may be less).
        let min_height = self.plots_min_height(ui).min(max_height);
        let height = self.settings.plots_height.clamp(min_height, max_height);
        let panel = egui::Panel::bottom("plots")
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
                        (height - handle.drag_delta().y).clamp(min_height, max_height);
                }
                self.plots(ui, actions);
            });
        self.panel_rects.push(("plots", panel.response.rect));
    }

    /// The plots' panel height below which a plot is too low to read: each signal plot and
    /// the error plot (with its header) at least [`panels::plots::min_plot_height`], plus the
    /// time axis.
    fn plots_min_height(&self, ui: &egui::Ui) -> f32 {
        let Some(recording) = &self.recording else {
            return 120.0;
        };
        let plot = panels::plots::min_plot_height(ui.ctx());
        let signals = panels::plots::plot_count(recording) as f32;
        let error = if recording.reference.is_some() {
            plot + ui.spacing().interact_size.y
        } else {
            0.0
        };
        let axis = 2.0 * ui.text_style_height(&egui::TextStyle::Small) + 16.0;
        // The panel's frame, the error plot's header row and the spacing around the plots.
        let margins = 32.0;
        (signals * (plot + ui.spacing().item_spacing.y) + error + axis + margins).max(120.0)
    }

    /// The error against the reference (if there is one) above the signal plots.
    fn plots(&self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let Some(recording) = self.recording.as_ref().filter(|_| self.live.is_none()) else {
            return;
        };
        if let Some(track) = &recording.reference {
            // One plot's share of the panel (the signals below take the rest), with its header.
            let plots = panels::plots::plot_count(recording).max(1) as f32 + 1.0;
            let h = (ui.available_height() / plots)
                .max(panels::plots::min_plot_height(ui.ctx()) + ui.spacing().interact_size.y);
            panels::reference::error_plot(
                ui,
                track,
                self.playback.time_secs,
                recording.duration_secs,
                h,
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
    }

    /// The left column: the filters and the reference above (scrolling on their own once they
    /// take more than [`FILTERS_SHARE`] of it, or leave the readouts less than
    /// [`READOUTS_ROOM`]), the readouts below, and on a tablet the info.
    fn left_column(&mut self, ui: &mut egui::Ui, with_info: bool, actions: &mut Vec<Action>) {
        if self.settings.show_readouts {
            let height = ui.available_height();
            let share = (height * FILTERS_SHARE)
                .min(height - READOUTS_ROOM)
                .max(FILTERS_MIN);
            egui::ScrollArea::vertical()
                .id_salt("filters_scroll")
                .max_height(share)
                .show(ui, |ui| {
                    self.filters_and_reference(ui, !self.settings.show_plots, actions);
                });
            ui.separator();
        }
        egui::ScrollArea::vertical()
            .id_salt("readouts_scroll")
            .show(ui, |ui| {
                if self.settings.show_readouts {
                    self.readouts(ui);
                }
                if with_info {
                    ui.separator();
                    egui::CollapsingHeader::new("Recording info")
                        .default_open(!self.settings.show_readouts)
                        .show(ui, |ui| panels::info::ui(ui, self.recording.as_ref()));
                }
            });
    }

    /// The filter picker and the reference with its scores (and its error plot when the plots
    /// are not shown).
    fn filters_and_reference(
        &mut self,
        ui: &mut egui::Ui,
        with_error_plot: bool,
        actions: &mut Vec<Action>,
    ) {
        let filters_input = filters_input(
            self.recording.as_ref(),
            self.live.as_ref(),
            self.playback.time_secs,
            self.settings.plot_window_secs,
        );
        panels::filters::ui(ui, &mut self.settings.filters, &filters_input);
        // While live the readouts show the live stream: no reference.
        let recording = self.recording.as_ref().filter(|_| self.live.is_none());
        let now_secs = self.playback.time_secs;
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
        if with_error_plot && let (Some(s), Some(track)) = (recording, track) {
            let height = 90.0 + ui.spacing().interact_size.y;
            panels::reference::error_plot(ui, track, now_secs, s.duration_secs, height, actions);
        }
    }

    /// The orientation readouts, of the live stream while live.
    /// The orientation readouts, then the local field (which north their heading is from),
    /// below them so that it never pushes the readouts out of view.
    fn readouts(&mut self, ui: &mut egui::Ui) {
        let input = self.readout_input();
        panels::readouts::ui_with_heading(ui, &input, self.field_cache.heading());
        ui.separator();
        crate::field::panel::ui(
            ui,
            &mut self.settings.field,
            &mut self.field_panel,
            &mut self.field_cache,
        );
    }

    /// The magnetometer cloud of the live stream or the recording.
    fn cloud(&mut self, ui: &mut egui::Ui) {
        // The raw cloud's reference sphere is the calibration in force's, labelled as the
        // Calibrate mode writes its field strength (without one, the view says what it drew).
        let guide = |cal: Option<&MagCalibration>, cloud: &PointCloud| {
            cal.map(|c| crate::calibrate::cloud::raw_guide(c, cloud.unit()))
        };
        if let Some(live) = &mut self.live {
            live.cloud.guide = guide(live.pipeline().calibration_in_force(), &live.cloud);
        } else if let Some(s) = &mut self.recording {
            s.cloud.guide = guide(s.mag_calibration.as_ref(), &s.cloud);
        }
        let (cloud, highlight, cal) = match (&self.live, &self.recording) {
            (Some(live), _) => (
                &live.cloud,
                live.mag_ut().as_ref().map(convert::vec_to_glam),
                live.pipeline().calibration_in_force(),
            ),
            (None, Some(s)) => (
                &s.cloud,
                s.mag_at(self.playback.time_secs)
                    .as_ref()
                    .map(convert::vec_to_glam),
                s.mag_calibration.as_ref(),
            ),
            (None, None) => (&self.empty_cloud, None, None),
        };
        // The raw readings lie on the calibration's ellipsoid, which reaches outside its
        // sphere along the soft iron's long axes: the view's labels keep clear of it too.
        let ellipsoid = cal.and_then(crate::calibrate::cloud::raw_ellipsoid);
        panels::point_cloud::ui(ui, &mut self.cloud_view, cloud, highlight, ellipsoid);
    }

    /// The other filters' orientations, drawn faintly beside the device.
    fn set_ghosts(&mut self) {
        let ghosts: Vec<glam::Quat> = match (&self.live, &self.recording) {
            (Some(live), _) => live.ghosts().iter().map(convert::quat_to_glam).collect(),
            (None, Some(s)) => s
                .ghosts_at(self.playback.time_secs)
                .iter()
                .map(|q| glam::Quat::from_xyzw(q.i, q.j, q.k, q.w))
                .collect(),
            (None, None) => Vec::new(),
        };
        // In the same earth frame as the device (see `scene`).
        let turn = convert::quat_to_glam(&self.shown_heading().apply(&UnitQuaternion::identity()));
        self.device_view.set_ghosts(
            ghosts
                .into_iter()
                .zip(crate::orientation::FILTER_COLOURS.iter().skip(1))
                .map(|(q, c)| (turn * q, *c))
                .collect(),
        );
    }

    /// The 3D device view (with the empty-state card when nothing is loaded).
    fn scene(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let q = self.live.as_ref().map_or_else(
            || self.current_earth_from_body(),
            crate::live::LiveSession::earth_from_body,
        );
        // In the readouts' earth frame: turned to true north when they are (one rule for both).
        let q = self.shown_heading().apply(&q);
        self.shown_earth_from_body = q;
        let empty = self.recording.is_none() && self.loading.is_none() && self.live.is_none();
        panels::scene::ui(
            ui,
            &mut self.device_view,
            convert::quat_to_glam(&q),
            empty,
            demo::has_demo(),
            actions,
        );
    }

    /// What the readouts show: the live stream's while live, else the recording's.
    fn readout_input(&self) -> panels::readouts::ReadoutInput {
        if let Some(live) = &self.live {
            live.readout_input()
        } else {
            self.recording_readouts()
        }
    }

    /// The heading the readouts and the 3D view show the orientation in: the setting's (true
    /// north with a declination) for an estimate whose heading comes from a magnetometer.
    fn shown_heading(&self) -> crate::field::Heading {
        self.field_cache
            .heading()
            .for_estimate(self.readout_input().heading_from_mag)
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
            mag_unit: self
                .recording
                .as_ref()
                .map_or("µT", |s| panels::plots::channel_units(s)[2]),
            heading_from_mag: self.recording.as_ref().is_some_and(|s| {
                s.mag_at(self.playback.time_secs).is_some()
                    && self
                        .settings
                        .filters
                        .slots()
                        .first()
                        .is_some_and(crate::orientation::FilterSlot::reads_mag)
            }),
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

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;

    use super::ImulabApp;
    use crate::bridge::Command;

    /// The Orientation mode's cloud on a tablet, the demo (its calibration in force) paused at
    /// moments spread over the recording: no raw reading is drawn under the sphere's or the
    /// current reading's label. The readings lie on the calibration's ellipsoid, which reaches
    /// outside the sphere drawn (of the same volume) along the soft iron's long axes.
    #[test]
    fn the_orientation_clouds_labels_keep_off_the_raw_readings() {
        let mut h = Harness::builder()
            .with_size(egui::vec2(820.0, 1180.0))
            .build_ui_state(
                |ui, app: &mut ImulabApp| app.ui_contents(ui),
                ImulabApp::new_for_tests(),
            );
        h.run_steps(4);
        let bridge = h.state().bridge();
        bridge.send(Command::SetPlaying { playing: false });
        let mut labelled = 0;
        for t in (0..60).step_by(3) {
            bridge.send(Command::Seek {
                time_secs: f64::from(t),
            });
            h.run_steps(2);
            bridge.request_layout_report();
            h.run_steps(1);
            let report = bridge.layout_report().expect("a report was asked for");
            let app = h.state();
            let (clip_from_world, scene) = app.cloud_view.last_scene.expect("the cloud drawn");
            let points = &app.recording.as_ref().expect("the demo").cloud.points_ut;
            // A point's sprite (3 points across) and the label's halo (a point round it).
            let reach = 0.5 * app.cloud_view.settings.point_size + 1.0;
            for label in report
                .labels
                .iter()
                .filter(|l| l.what.starts_with("|m| = ") || l.what.starts_with("B = "))
            {
                labelled += 1;
                let [x0, y0, x1, y1] = label.rect;
                let rect =
                    egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1)).expand(reach);
                let under = points.iter().find_map(|p| {
                    let at = glam::Vec2::new(scene.min.x, scene.min.y);
                    let size = glam::Vec2::new(scene.width(), scene.height());
                    crate::render::camera::project_to_screen(&clip_from_world, *p, at, size)
                        .map(|s| egui::pos2(s.x, s.y))
                        .filter(|s| rect.contains(*s))
                });
                assert!(
                    under.is_none(),
                    "at {t} s: {:?} at {:?} over a reading drawn at {under:?}",
                    label.what,
                    label.rect
                );
            }
        }
        assert!(labelled >= 30, "{labelled} labels in 20 frames");
    }
}
