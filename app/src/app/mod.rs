//! The top-level application state and the frame loop.
//!
//! Each frame: take the embedder's [`Command`](crate::bridge::Command)s, pick up dropped files
//! and finished background work, advance loading and the orientation filter a bounded amount,
//! advance playback, draw the panels, apply the panels' [`Action`](crate::panels::Action)s and
//! publish a [`Status`](crate::bridge::Status).
//!
//! [`ImulabApp`]'s state and the frame loop are here; each concern has its own file, an
//! inherent `impl ImulabApp` block over the same state:
//!
//! | file | what it does |
//! |---|---|
//! | `layout.rs` | the frame's panels: top bar, strips, playback bar, the mode in the centre |
//! | `actions.rs` | the panels' actions and the playback keys |
//! | `commands.rs` | the embedder's commands in, the status out |
//! | `loading.rs` | recordings opened, dropped or handed in; the demo; a reference beside them |
//! | `saving.rs` | the saved session: written, reopened; the save dialog's outcome |
//! | `restore.rs` | an unfinished journal offered and restored; the calibration noted for the platform |
//! | `live_actions.rs` | live connect, close and recording; the Calibrate mode's live snapshot |
//! | `model.rs` | the user's device model |
//! | `theme.rs` | dark or light, feathering, panel fills, text sizes, touch spacing |
//! | `layout_check.rs` | the layout report: panels and text outside the window or cut |
//! | `filters_input.rs` | what the filter panel draws from |

mod actions;
mod commands;
mod filters_input;
mod layout;
mod layout_check;
mod live_actions;
mod loading;
mod model;
mod restore;
mod saving;
mod theme;

use std::sync::Arc;

use eframe::glow;
use nalgebra::UnitQuaternion;

use crate::bridge::Bridge;
use crate::live::journal::JournalFactory;
use crate::loaded_recording::LoadedRecording;
use crate::loader::Background;
use crate::playback::Playback;
use crate::render::{DeviceView, PointCloud, PointCloudView};
use crate::settings::{
    DEVICE_VIEW_KEY, MODEL_KEY, POINT_CLOUD_KEY, SETTINGS_KEY, Settings, StoredModel,
};

pub use layout::PhoneTab;
pub use live_actions::LIVE_SNAPSHOT_LABEL;
use live_actions::LiveSnapshot;
use loading::Loading;
pub use loading::default_fit;
use restore::Restore;

/// The imulab application.
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent flags of the app's state (dialogs, repaint, applied styles)"
)]
pub struct ImulabApp {
    bridge: Bridge,
    settings: Settings,
    playback: Playback,
    recording: Option<LoadedRecording>,
    loading: Option<Loading>,
    /// A sidecar opened on its own, waiting for its recording.
    sidecar: loading::SidecarSlot,
    model_pick: Option<Background>,
    reference_pick: Option<Background>,
    saving: Option<Background>,
    /// Where the last save went (a line for the user), once one succeeded.
    last_saved: Option<String>,
    model: Option<StoredModel>,
    device_view: DeviceView,
    cloud_view: PointCloudView,
    empty_cloud: PointCloud,
    learn: crate::learn::LearnMode,
    calibrate: crate::calibrate::CalibrateMode,
    /// The Calibrate mode's guided gyro and accelerometer page.
    guided: crate::guided::GuidedMode,
    /// The Local field section's state between frames (the place is in the settings).
    field_panel: crate::field::panel::FieldPanel,
    /// The local field and heading of the field settings, evaluated when they change.
    field_cache: crate::field::LocalFieldCache,
    /// The orientation the 3D view shows, `earth_from_body` in the heading's earth frame (true
    /// north when the heading is true): what the readouts show too.
    shown_earth_from_body: UnitQuaternion<f64>,
    /// The live device session; while open the Orientation mode shows it.
    live: Option<crate::live::LiveSession>,
    /// The live samples the Calibrate mode works on while live (a snapshot, retaken on request).
    live_snapshot: Option<LiveSnapshot>,
    /// The app's clock at the last frame, seconds (egui's input time).
    last_time_secs: f64,
    error: Option<String>,
    last_error: Option<String>,
    show_about: bool,
    frame_count: u64,
    cpu_ms_per_frame: Option<f64>,
    generation: u64,
    continuous_repaint: bool,
    applied_dark_mode: Option<bool>,
    applied_anti_aliasing: Option<bool>,
    /// The screen class the spacing was last set for (see `theme.rs`).
    applied_screen: Option<crate::screen::ScreenClass>,
    /// The Orientation mode's section shown below the 3D view on a phone.
    phone_tab: layout::PhoneTab,
    /// The top-level panels drawn this frame, for the layout report.
    panel_rects: Vec<(&'static str, egui::Rect)>,
    transparent_panels: bool,
    software_renderer: bool,
    /// Makes the live recordings' journal stores (`None`: recordings are not journaled).
    journal_factory: Option<JournalFactory>,
    /// An unfinished journal of an earlier run (see [`crate::live::journal`]).
    restore: Option<Restore>,
    /// The calibration last handed to the platform (the browser's panic download), once
    /// `calibration_noted`.
    noted_calibration: Option<crate::saved_session::StoredCalibration>,
    calibration_noted: bool,
}

impl ImulabApp {
    /// Create the app from eframe's creation context (native): restores persisted settings and
    /// the user's model, and starts playing the embedded demo.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        Self::with_bridge(cc, Bridge::default())
    }

    /// Create the app with an embedder's bridge (the web crate keeps a clone to serve
    /// `window.imulab`).
    pub fn with_bridge(cc: &eframe::CreationContext<'_>, bridge: Bridge) -> Self {
        crate::platform::install_fonts(&cc.egui_ctx);
        let mut app = Self::from_parts(cc.storage, cc.gl.clone(), bridge);
        app.set_journal_factory(Some(std::rc::Rc::new(crate::platform::journal_store)));
        app
    }

    /// Create the app from its parts, without a creation context (tests: no storage, no GL).
    pub fn from_parts(
        storage: Option<&dyn eframe::Storage>,
        gl: Option<Arc<glow::Context>>,
        bridge: Bridge,
    ) -> Self {
        let settings = Settings::load(storage);
        let software_renderer = gl
            .as_deref()
            .is_some_and(crate::render::is_software_renderer);
        crate::render::set_software_rasteriser(software_renderer);
        let playback = settings.playback();
        let mut app = Self {
            bridge,
            playback,
            recording: None,
            loading: None,
            sidecar: loading::SidecarSlot::default(),
            model_pick: None,
            reference_pick: None,
            saving: None,
            last_saved: None,
            model: None,
            device_view: DeviceView::new(gl.clone()),
            cloud_view: PointCloudView::new(gl.clone()),
            learn: crate::learn::LearnMode::new(gl.clone()),
            calibrate: crate::calibrate::CalibrateMode::new(gl),
            guided: crate::guided::GuidedMode::default(),
            field_panel: crate::field::panel::FieldPanel::default(),
            field_cache: crate::field::LocalFieldCache::default(),
            shown_earth_from_body: UnitQuaternion::identity(),
            live: None,
            live_snapshot: None,
            last_time_secs: 0.0,
            empty_cloud: PointCloud::default(),
            error: None,
            last_error: None,
            show_about: false,
            frame_count: 0,
            cpu_ms_per_frame: None,
            generation: 0,
            continuous_repaint: true,
            applied_dark_mode: None,
            applied_anti_aliasing: None,
            applied_screen: None,
            phone_tab: layout::PhoneTab::default(),
            panel_rects: Vec::new(),
            transparent_panels: false,
            software_renderer,
            settings,
            journal_factory: None,
            restore: None,
            noted_calibration: None,
            calibration_noted: false,
        };
        if let Some(s) = storage {
            if let Some(v) = crate::settings::get_json(s, DEVICE_VIEW_KEY) {
                app.device_view.settings = v;
            }
            if let Some(v) = crate::settings::get_json(s, POINT_CLOUD_KEY) {
                app.cloud_view.settings = v;
            }
        }
        if let Some(model) = StoredModel::load(storage) {
            app.apply_model(model.name.clone(), model.obj_text.as_bytes());
        }
        app.load_demo();
        app
    }

    /// The app for UI tests: no storage, no GL, a fresh bridge, no continuous repaint (so
    /// `Harness::run` settles), the demo loaded if one is embedded.
    pub fn new_for_tests() -> Self {
        let mut app = Self::from_parts(None, None, Bridge::default());
        app.continuous_repaint = false;
        app
    }

    /// Tell the app it renders on a software rasteriser (the web crate knows from WebGL's debug
    /// extension; natively the GL renderer string says so): cheaper 2D drawing by default.
    pub fn set_software_renderer(&mut self, software: bool) {
        self.software_renderer = software;
        crate::render::set_software_rasteriser(software);
    }

    /// Whether the app renders on a software rasteriser.
    pub fn software_renderer(&self) -> bool {
        self.software_renderer
    }

    /// A clone of the bridge (send commands, read the status).
    pub fn bridge(&self) -> Bridge {
        self.bridge.clone()
    }

    /// Request a repaint every frame while playing or loading (the default). Tests turn it off
    /// and step frames themselves.
    pub fn set_continuous_repaint(&mut self, on: bool) {
        self.continuous_repaint = on;
    }

    /// The playback state.
    pub fn playback(&self) -> &Playback {
        &self.playback
    }

    /// The loaded recording, if any.
    pub fn recording(&self) -> Option<&LoadedRecording> {
        self.recording.as_ref()
    }

    /// Samples in the live snapshot the Calibrate mode fits (while live).
    pub fn live_snapshot_samples(&self) -> Option<usize> {
        self.live_snapshot
            .as_ref()
            .map(|s| s.recording.samples().len())
    }

    /// The Calibrate mode (its current fit, for tests and embedders).
    pub fn calibrate_mode(&self) -> &crate::calibrate::CalibrateMode {
        &self.calibrate
    }

    /// The Calibrate mode's guided gyro and accelerometer page (its progress and fit).
    pub fn guided_mode(&self) -> &crate::guided::GuidedMode {
        &self.guided
    }

    /// The live device session, if one is open.
    pub fn live(&self) -> Option<&crate::live::LiveSession> {
        self.live.as_ref()
    }

    /// The live device session, mutable (tests edit the simulated device's settings).
    pub fn live_mut_for_tests(&mut self) -> Option<&mut crate::live::LiveSession> {
        self.live.as_mut()
    }

    /// The current settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Run these orientation filters (what the side panel's filter picker edits): applied to
    /// the recording (recomputed progressively) and to the live stream (parameter edits keep
    /// the filters' state) from the next frame; persisted with the settings.
    pub fn set_filters(&mut self, choice: crate::orientation::FilterChoice) {
        self.settings.filters = choice;
    }

    /// The error shown in the banner, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// The user's device model's name (`None`: the built-in circuit board).
    pub fn model_name(&self) -> Option<&str> {
        self.model.as_ref().map(|m| m.name.as_str())
    }

    /// How many times the local field has been evaluated (the model run on the typed place).
    pub fn field_evaluations(&self) -> u64 {
        self.field_cache.evaluations()
    }

    /// The orientation the Orientation mode's 3D view showed last frame: `earth_from_body`
    /// with the heading's declination applied, as in the readouts.
    pub fn shown_earth_from_body(&self) -> UnitQuaternion<f64> {
        self.shown_earth_from_body
    }

    /// Orientation `earth_from_body` (NED) at the playback position (identity when empty).
    pub fn current_earth_from_body(&self) -> UnitQuaternion<f64> {
        self.recording
            .as_ref()
            .map_or_else(UnitQuaternion::identity, |s| {
                s.earth_from_body_at(self.playback.time_secs)
            })
    }

    /// Draw the whole UI into `ui` (also used by the kittest UI tests, which have no `Frame`).
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.apply_theme(&ctx);
        // A layout made for a finger, or a screen that has been touched (a tablet held
        // sideways is laid out as a laptop), names the gestures that move the 3D views.
        let touch = crate::screen::ScreenClass::of(&ctx).is_touch()
            || ctx.input(egui::InputState::has_touch_screen);
        crate::render::set_touch_hints(&ctx, touch);
        let duration = self.recording.as_ref().map(|s| s.duration_secs);
        // Once per frame, not per layout pass (egui may run a frame twice after a discard).
        if ctx.current_pass_index() == 0 {
            self.handle_commands(&ctx);
            self.handle_dropped_files(&ctx);
            self.step_restore();
            self.step_loading();
            self.poll_model_pick();
            self.poll_reference_pick();
            self.poll_saving();
            if let Some(recording) = &mut self.recording {
                recording.set_filters(&self.settings.filters);
                recording.step_orientation();
            }
            self.last_time_secs = ctx.input(|i| i.time);
            if let Some(live) = &mut self.live {
                live.set_ximu3_earth_frame(self.settings.connect.ximu3_earth_frame);
                live.set_filters(&self.settings.filters);
                live.step(self.last_time_secs);
            }
            if let Some(snapshot) = &mut self.live_snapshot {
                snapshot.recording.step_orientation();
            }
            self.handle_keys(&ctx);
            let dt_secs = f64::from(ctx.input(|i| i.stable_dt).min(0.1));
            self.playback.advance(dt_secs, duration.unwrap_or(0.0));
            self.frame_count += 1;
        }
        let duration = self.recording.as_ref().map(|s| s.duration_secs);

        let mut actions = Vec::new();
        self.layout(ui, &mut actions);
        for action in actions {
            self.apply_action(&action, &ctx);
        }
        if let Some(answer) = self.restore_prompt(&ctx) {
            self.answer_restore(answer);
        }
        self.note_calibration();

        self.publish_status();
        self.publish_layout_report(&ctx);
        let busy = self.loading.is_some()
            || self.restore_busy()
            || self
                .recording
                .as_ref()
                .is_some_and(|s| !s.orientation.is_done());
        let live = self
            .live
            .as_ref()
            .is_some_and(crate::live::LiveSession::is_connected);
        if busy
            || (self.continuous_repaint && (live || (self.playback.playing && duration.is_some())))
        {
            ctx.request_repaint();
        }
    }

    fn show_error(&mut self, message: String) {
        log::warn!("{message}");
        self.error = Some(message.clone());
        self.last_error = Some(message);
    }
}

impl eframe::App for ImulabApp {
    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        // The panels' colour (they are drawn without a fill, see `apply_theme`).
        let visuals = if self.settings.dark_mode {
            egui::Visuals::dark()
        } else {
            egui::Visuals::light()
        };
        visuals.panel_fill.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.cpu_ms_per_frame = frame.info().cpu_usage.map(|s| f64::from(s) * 1e3);
        self.ui_contents(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.settings.playback_speed = self.playback.speed;
        self.settings.looping = self.playback.looping;
        crate::settings::set_json(storage, SETTINGS_KEY, &self.settings);
        crate::settings::set_json(storage, DEVICE_VIEW_KEY, &self.device_view.settings);
        crate::settings::set_json(storage, POINT_CLOUD_KEY, &self.cloud_view.settings);
        match &self.model {
            Some(model) if !model.obj_text.is_empty() => {
                crate::settings::set_json(storage, MODEL_KEY, model);
            }
            _ => storage.remove_string(MODEL_KEY),
        }
    }

    fn on_exit(&mut self, _gl: Option<&glow::Context>) {
        // A recording still running stays in its journal (offered on the next start).
        if let Some(live) = &mut self.live {
            live.flush_journal();
        }
        self.device_view.destroy();
        self.cloud_view.destroy();
        self.learn.destroy();
        self.calibrate.destroy();
    }
}
