//! The top-level application state, the frame loop and the layout.
//!
//! Each frame: take the embedder's [`Command`]s, pick up dropped files and finished background
//! work, advance loading and the orientation filter a bounded amount, advance playback, draw the
//! panels, apply the panels' [`Action`]s and publish a [`Status`].

use std::sync::Arc;

use eframe::glow;
use nalgebra::UnitQuaternion;

use crate::bridge::{Bridge, Command, Status};
use crate::live::journal::{JournalFactory, JournalMeta, JournalStore, Pending};
use crate::loader::{BYTES_PER_FRAME, Background, ChunkedLoad, Outcome};
use crate::panels::{self, Action};
use crate::playback::Playback;
use crate::render::{DeviceView, PointCloud, PointCloudView, mesh::Mesh};
use crate::session::Session;
use crate::settings::{
    DEVICE_VIEW_KEY, MODEL_KEY, Mode, POINT_CLOUD_KEY, SETTINGS_KEY, Settings, StoredModel,
};
use crate::{convert, demo, platform};

/// A load in progress.
/// Label of the button that (re)takes the live samples for the Calibrate mode.
pub const LIVE_SNAPSHOT_LABEL: &str = "Take a new snapshot";

/// The live samples the Calibrate mode fits while live.
struct LiveSnapshot {
    /// The samples as a recording (raw magnetometer).
    session: Session,
    /// App time it was taken, seconds.
    taken_at_secs: f64,
}

/// An unfinished journal of an earlier run: looking for it, offering it, restoring it.
enum Restore {
    /// The store is looking (the browser answers asynchronously).
    Checking(Box<dyn JournalStore>),
    /// The prompt is shown.
    Offered(Box<dyn JournalStore>, JournalMeta),
    /// Reading the journal's bytes.
    Reading(Box<dyn JournalStore>, JournalMeta),
    /// The bytes are being parsed as the recording `meta.restored_name()`.
    Parsing(Box<dyn JournalStore>, JournalMeta),
    /// Answered; what the status says.
    Done(crate::bridge::RestoreStatus),
}

impl Restore {
    fn status(&self) -> crate::bridge::RestoreStatus {
        let (state, meta) = match self {
            Self::Checking(_) => {
                return crate::bridge::RestoreStatus {
                    state: "checking".to_owned(),
                    ..Default::default()
                };
            }
            Self::Done(status) => return status.clone(),
            Self::Offered(_, m) => ("offered", m),
            Self::Reading(_, m) | Self::Parsing(_, m) => ("loading", m),
        };
        restore_status(state, meta, None)
    }
}

fn restore_status(
    state: &str,
    meta: &JournalMeta,
    message: Option<String>,
) -> crate::bridge::RestoreStatus {
    crate::bridge::RestoreStatus {
        state: state.to_owned(),
        source: meta.source.clone(),
        samples: meta.samples,
        duration_secs: meta.duration_secs(),
        started_unix_ms: meta.started_unix_ms,
        name: meta.restored_name(),
        message,
    }
}

enum Loading {
    /// Bytes in memory, parsed a chunk per frame.
    Chunked(ChunkedLoad),
    /// Work running outside the frame loop (a thread, a browser callback).
    Background(Background),
}

/// The imulab application.
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent flags of the app's state (dialogs, repaint, applied styles)"
)]
pub struct ImulabApp {
    bridge: Bridge,
    settings: Settings,
    playback: Playback,
    session: Option<Session>,
    loading: Option<Loading>,
    model_pick: Option<Background>,
    reference_pick: Option<Background>,
    saving: Option<Background>,
    model: Option<StoredModel>,
    device_view: DeviceView,
    cloud_view: PointCloudView,
    empty_cloud: PointCloud,
    learn: crate::learn::LearnMode,
    calibrate: crate::calibrate::CalibrateMode,
    /// The live device session (issue 5); while open the Orientation mode shows it.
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
    transparent_panels: bool,
    software_renderer: bool,
    /// Makes the live recordings' journal stores (`None`: recordings are not journaled).
    journal_factory: Option<JournalFactory>,
    /// An unfinished journal of an earlier run (see [`crate::live::journal`]).
    restore: Option<Restore>,
    /// The calibration last handed to the platform (the browser's panic download), once
    /// `calibration_noted`.
    noted_calibration: Option<crate::session_file::StoredCalibration>,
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

    /// Journal live recordings through stores from `factory` (the app started by eframe uses
    /// the platform's: a file natively, `IndexedDB` in the browser; tests pass their own), and
    /// look for an unfinished journal of an earlier run to offer. `None`: no journal.
    pub fn set_journal_factory(&mut self, factory: Option<JournalFactory>) {
        self.restore = factory.as_ref().and_then(|f| f()).map(Restore::Checking);
        self.journal_factory = factory;
        self.step_restore();
    }

    /// Whether the restore prompt is shown.
    pub fn restore_offered(&self) -> bool {
        matches!(self.restore, Some(Restore::Offered(..)))
    }

    /// Answer the restore prompt: restore the journal as a recording, or discard it (ignored
    /// when no prompt is shown).
    pub fn answer_restore(&mut self, restore: bool) {
        let Some(Restore::Offered(mut store, meta)) = self.restore.take() else {
            return;
        };
        self.restore = Some(if restore {
            store.start_load();
            Restore::Reading(store, meta)
        } else {
            store.clear();
            Restore::Done(restore_status("discarded", &meta, None))
        });
        self.step_restore();
    }

    /// Advance the restore check and load (each frame).
    fn step_restore(&mut self) {
        match self.restore.take() {
            Some(Restore::Checking(mut store)) => {
                self.restore = match store.pending() {
                    Pending::Checking => Some(Restore::Checking(store)),
                    Pending::None => None,
                    Pending::Found(meta) => Some(Restore::Offered(store, *meta)),
                };
            }
            Some(Restore::Reading(mut store, meta)) => {
                self.restore = Some(match store.poll_load() {
                    None => Restore::Reading(store, meta),
                    Some(Ok(bytes)) => {
                        self.load_bytes(
                            meta.restored_name(),
                            crate::live::journal::journal_bytes(bytes),
                        );
                        Restore::Parsing(store, meta)
                    }
                    Some(Err(e)) => {
                        self.show_error(format!("Could not restore the live recording: {e}"));
                        Restore::Done(restore_status("failed", &meta, Some(e)))
                    }
                });
            }
            other => self.restore = other,
        }
    }

    /// A load finished: if it was the restored journal's, re-apply its calibration and let
    /// the store remove (or keep) the journal. `loaded`: whether it gave a recording.
    fn finish_restore(&mut self, name: &str, loaded: Result<(), &str>) {
        let Some(Restore::Parsing(mut store, meta)) = self.restore.take() else {
            return;
        };
        if meta.restored_name() != name {
            self.restore = Some(Restore::Parsing(store, meta));
            return;
        }
        let status = match loaded {
            Ok(()) => {
                let mut problem = None;
                if let Some(session) = &mut self.session {
                    match meta
                        .calibration
                        .as_ref()
                        .map(crate::session_file::StoredCalibration::to_calibration)
                    {
                        Some(Ok(c)) => session.set_mag_calibration(Some(c)),
                        Some(Err(e)) => problem = Some(e),
                        None => {}
                    }
                }
                if let Some(e) = problem {
                    self.show_error(format!(
                        "The live recording was restored, its calibration was not: {e}"
                    ));
                }
                // A recording started since then journals to the same store: leave it be.
                let recording = self.live.as_ref().is_some_and(|l| l.recorder().is_some());
                let kept = if recording {
                    None
                } else {
                    store.keep_restored()
                };
                restore_status("restored", &meta, kept)
            }
            Err(e) => restore_status("failed", &meta, Some(e.to_owned())),
        };
        self.restore = Some(Restore::Done(status));
    }

    /// The restore prompt (a modal window) while a journal is offered; the answer, if given.
    fn restore_prompt(&self, ctx: &egui::Context) -> Option<bool> {
        use crate::live::journal::{DISCARD_LABEL, RESTORE_HEADING, RESTORE_LABEL};
        let Some(Restore::Offered(_, meta)) = &self.restore else {
            return None;
        };
        let mut answer = None;
        let now = crate::platform::unix_time_ms();
        egui::Modal::new(egui::Id::unique("restore_journal")).show(ctx, |ui| {
            ui.set_max_width(460.0);
            ui.heading(RESTORE_HEADING);
            ui.label(
                "imulab was closed (or stopped) while a live recording was running. What was                  recorded up to the last second was kept:",
            );
            ui.add_space(4.0);
            for line in meta.describe(now) {
                ui.label(line);
            }
            ui.add_space(4.0);
            ui.label(
                "Restore opens it as a recording (replay it with the playback bar, save it with                  Save session); Discard deletes it.",
            );
            ui.add_space(6.0);
            ui.horizontal(|ui| {
                if ui.button(RESTORE_LABEL).clicked() {
                    answer = Some(true);
                }
                if ui.button(DISCARD_LABEL).clicked() {
                    answer = Some(false);
                }
            });
        });
        answer
    }

    /// Hand the calibration in force to the platform when it changed (the browser's panic
    /// overlay offers it for download with the journaled recording).
    fn note_calibration(&mut self) {
        let current = match &self.live {
            Some(live) => live.pipeline().calibration_in_force(),
            None => self
                .session
                .as_ref()
                .and_then(|s| s.mag_calibration.as_ref()),
        }
        .map(crate::session_file::StoredCalibration::from);
        if !self.calibration_noted || self.noted_calibration != current {
            let json = current.as_ref().and_then(|c| serde_json::to_string(c).ok());
            crate::platform::note_calibration(json.as_deref());
            self.noted_calibration = current;
            self.calibration_noted = true;
        }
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
            session: None,
            loading: None,
            model_pick: None,
            reference_pick: None,
            saving: None,
            model: None,
            device_view: DeviceView::new(gl.clone()),
            cloud_view: PointCloudView::new(gl.clone()),
            learn: crate::learn::LearnMode::new(gl.clone()),
            calibrate: crate::calibrate::CalibrateMode::new(gl),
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
    pub fn session(&self) -> Option<&Session> {
        self.session.as_ref()
    }

    /// Samples in the live snapshot the Calibrate mode fits (while live).
    pub fn live_snapshot_samples(&self) -> Option<usize> {
        self.live_snapshot
            .as_ref()
            .map(|s| s.session.samples().len())
    }

    /// The Calibrate mode (its current fit, for tests and embedders).
    pub fn calibrate_mode(&self) -> &crate::calibrate::CalibrateMode {
        &self.calibrate
    }

    /// The live device session, if one is open.
    pub fn live(&self) -> Option<&crate::live::LiveSession> {
        self.live.as_ref()
    }

    /// What the filter panel is drawing from now: the running filters' state, the plots'
    /// trace and the true gyro bias where it is known (tests check the panel's input with it).
    pub fn filters_input(&self) -> panels::filters::FiltersInput {
        filters_input(
            self.session.as_ref(),
            self.live.as_ref(),
            self.playback.time_secs,
            self.settings.plot_window_secs,
        )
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

    /// Orientation `earth_from_body` (NED) at the playback position (identity when empty).
    pub fn current_earth_from_body(&self) -> UnitQuaternion<f64> {
        self.session
            .as_ref()
            .map_or_else(UnitQuaternion::identity, |s| {
                s.earth_from_body_at(self.playback.time_secs)
            })
    }

    /// Start loading the recording at `path` (read and parsed in the background natively; a no-op
    /// in the browser, which has no paths).
    pub fn load_path(&mut self, path: std::path::PathBuf, ctx: &egui::Context) {
        if let Some(bg) = platform::load_path(path, ctx) {
            self.loading = Some(Loading::Background(bg));
        }
    }

    /// Start loading `bytes` as a recording named `name` (parsed a chunk per frame).
    pub fn load_bytes(&mut self, name: String, bytes: Vec<u8>) {
        self.loading = Some(Loading::Chunked(ChunkedLoad::new(name, bytes)));
    }

    /// Use this magnetometer calibration for the loaded recording's orientation (`None`: raw
    /// readings), as the Calibrate mode's "Apply to orientation" does.
    pub fn set_mag_calibration(
        &mut self,
        calibration: Option<imulab_core::calibration::MagCalibration>,
    ) {
        if let Some(session) = &mut self.session {
            session.set_mag_calibration(calibration);
        }
    }

    /// Load the embedded demo recording at once (it is small) and play it from the start.
    pub fn load_demo(&mut self) {
        if !demo::has_demo() {
            return;
        }
        let outcome =
            ChunkedLoad::new(demo::DEMO_NAME.to_owned(), demo::DEMO_BYTES.to_vec()).run_to_end();
        self.loading = None;
        self.handle_outcome(outcome);
        if let Some(session) = &mut self.session {
            // The demo plays calibrated: its magnetometer has the simulator's hard and soft
            // iron, which raw would turn every filter's heading ≈ 15° off its truth. The
            // calibration is the recording's own fit with the Calibrate mode's default options,
            // exactly what Calibrate → Apply gives (and "Use raw readings" there takes it back).
            if let Some(calibration) = default_fit(session) {
                session.set_mag_calibration(Some(calibration));
            }
            while !session.orientation.is_done() {
                session.step_orientation();
            }
            // The simulator's truth of the demo: the error plots with no file at all.
            if let Some(rows) = crate::reference::demo_truth(session.samples()) {
                // The samples are the simulator's (checked): its gyro bias is the truth too.
                session.true_gyro_bias_rad_per_s =
                    Some(demo::demo_sim_config().gyro_bias_rad_per_s.into());
                match crate::reference::ReferenceTrack::new(
                    crate::reference::DEMO_TRUTH_NAME,
                    rows,
                    session.samples(),
                    crate::reference::FrameChoice::Fixed(imulab_core::filter::EarthFrame::Ned),
                ) {
                    Ok(track) => session.set_reference(Some(track)),
                    Err(e) => log::warn!("demo truth: {e}"),
                }
            }
        }
        self.playback.playing = true;
    }

    /// Use `bytes` as the reference orientation of the loaded recording (BROAD's truth, an
    /// orientation CSV; see [`crate::reference`]); a failure shows in the banner.
    pub fn load_reference(&mut self, name: &str, bytes: &[u8]) {
        let result = match &mut self.session {
            Some(session) => session.load_reference(name, bytes),
            None => Err("open a recording first: a reference is compared with one".to_owned()),
        };
        if let Err(e) = result {
            self.show_error(format!("Could not use {name} as the reference: {e}"));
        }
    }

    /// Draw the whole UI into `ui` (also used by the kittest UI tests, which have no `Frame`).
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.apply_theme(&ctx);
        let duration = self.session.as_ref().map(|s| s.duration_secs);
        // Once per frame, not per layout pass (egui may run a frame twice after a discard).
        if ctx.current_pass_index() == 0 {
            self.handle_commands(&ctx);
            self.handle_dropped_files(&ctx);
            self.step_restore();
            self.step_loading();
            self.poll_model_pick();
            self.poll_reference_pick();
            self.poll_saving();
            if let Some(session) = &mut self.session {
                session.set_filters(&self.settings.filters);
                session.step_orientation();
            }
            self.last_time_secs = ctx.input(|i| i.time);
            if let Some(live) = &mut self.live {
                live.set_ximu3_earth_frame(self.settings.connect.ximu3_earth_frame);
                live.set_filters(&self.settings.filters);
                live.step(self.last_time_secs);
            }
            if let Some(snapshot) = &mut self.live_snapshot {
                snapshot.session.step_orientation();
            }
            self.handle_keys(&ctx);
            let dt_secs = f64::from(ctx.input(|i| i.stable_dt).min(0.1));
            self.playback.advance(dt_secs, duration.unwrap_or(0.0));
            self.frame_count += 1;
        }
        let duration = self.session.as_ref().map(|s| s.duration_secs);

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
        let busy = self.loading.is_some()
            || matches!(
                self.restore,
                Some(Restore::Checking(_) | Restore::Reading(..))
            )
            || self
                .session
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

    fn layout(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let file_name = self.session.as_ref().map(|s| s.name.clone());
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
                can_save_session: self.session.is_some() || self.live.is_some(),
            },
            actions,
        );
        if let Some(message) = &self.error {
            panels::banner::ui(ui, message, actions);
        }
        self.loading_strip(ui);

        let duration = self.session.as_ref().map(|s| s.duration_secs);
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
                let (session, time_secs) = match (&self.live, &self.live_snapshot) {
                    (Some(_), Some(snapshot)) => {
                        (Some(&snapshot.session), snapshot.session.duration_secs)
                    }
                    _ => (self.session.as_ref(), self.playback.time_secs),
                };
                let mut ctx = crate::calibrate::CalibrateContext {
                    session,
                    playback_time_secs: time_secs,
                    earth_from_body: self.current_earth_from_body(),
                    actions,
                };
                self.calibrate.ui(ui, &mut ctx);
            }
            Mode::Learn => {
                let mut ctx = crate::learn::LearnContext {
                    recorded_earth_from_body: self
                        .session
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
            && let Some(session) = &self.session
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
                    if let Some(track) = &session.reference {
                        // 30 % of the panel above the signals (which take the rest).
                        let h = (ui.available_height() * 0.3).max(60.0);
                        panels::reference::error_plot(
                            ui,
                            track,
                            self.playback.time_secs,
                            session.duration_secs,
                            h - ui.spacing().interact_size.y,
                            actions,
                        );
                    }
                    panels::plots::ui(
                        ui,
                        session,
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
                self.session.as_ref(),
                self.live.as_ref(),
                self.playback.time_secs,
                self.settings.plot_window_secs,
            );
            let filters = &mut self.settings.filters;
            // While live the readouts show the live stream: no reference.
            let session = self.session.as_ref().filter(|_| self.live.is_none());
            let plot_in_side = !self.settings.show_plots;
            let now_secs = self.playback.time_secs;
            let panel = egui::Panel::left("readouts")
                .resizable(true)
                .default_size(self.settings.readouts_width)
                .min_size(200.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        panels::filters::ui(ui, filters, &filters_input);
                        let track = session.and_then(|s| s.reference.as_ref());
                        let now: Vec<Option<f64>> = match (session, track) {
                            (Some(s), Some(t)) => (0..t.scores().len())
                                .map(|k| {
                                    t.error_at(&s.orientation, k, s.index_at(now_secs))
                                        .map(|e| e.total_rad)
                                })
                                .collect(),
                            _ => Vec::new(),
                        };
                        panels::reference::section(ui, track, &now, session.is_some(), actions);
                        if plot_in_side && let (Some(s), Some(track)) = (session, track) {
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
                        panels::readouts::ui(ui, &input);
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
                                    panels::info::ui(ui, self.session.as_ref());
                                });
                            });
                    }
                    if self.settings.show_point_cloud {
                        let (cloud, highlight) = match (&self.live, &self.session) {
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

        let ghosts: Vec<glam::Quat> = match (&self.live, &self.session) {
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
        let empty = self.session.is_none() && self.loading.is_none() && self.live.is_none();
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
                .session
                .as_ref()
                .map(|s| s.index_at(self.playback.time_secs)),
            has_gyro: self
                .session
                .as_ref()
                .is_none_or(|s| s.orientation.has_gyro()),
            filter_fraction: self
                .session
                .as_ref()
                .map_or(1.0, |s| s.orientation.fraction()),
            sample: self.session.as_ref().and_then(|s| {
                s.samples()
                    .get(s.index_at(self.playback.time_secs))
                    .copied()
            }),
            mag_ut: self
                .session
                .as_ref()
                .and_then(|s| s.mag_at(self.playback.time_secs)),
        }
    }

    fn loading_strip(&self, ui: &mut egui::Ui) {
        let Some((name, fraction)) = self.loading_progress() else {
            return;
        };
        egui::Panel::top("loading").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.add(
                    egui::ProgressBar::new(fraction as f32)
                        .text(format!("Loading {name}… {:.0}%", fraction * 100.0)),
                );
            });
        });
    }

    fn loading_progress(&self) -> Option<(String, f64)> {
        match self.loading.as_ref()? {
            Loading::Chunked(load) => Some((load.name().to_owned(), load.fraction())),
            Loading::Background(bg) => bg.progress(),
        }
    }

    fn apply_action(&mut self, action: &Action, ctx: &egui::Context) {
        match action {
            Action::OpenRecording => {
                if let Some(bg) = platform::open_recording(ctx) {
                    self.loading = Some(Loading::Background(bg));
                }
            }
            Action::OpenModel => self.model_pick = platform::pick_model_file(ctx),
            Action::ResetModel => {
                self.model = None;
                self.device_view.reset_model();
            }
            Action::LoadDemo => self.load_demo(),
            Action::DismissError => self.error = None,
            Action::Seek(t) => {
                let duration = self.session.as_ref().map_or(0.0, |s| s.duration_secs);
                self.playback.seek(*t, duration);
            }
            Action::SetMagCalibration(cal) => {
                if let Some(live) = &mut self.live {
                    // While live the Calibrate mode works on a snapshot: its calibration goes
                    // to the live orientation (and is what Send Cal sends).
                    live.set_fixed_calibration(cal.clone());
                    if let Some(snapshot) = &mut self.live_snapshot {
                        snapshot.session.set_mag_calibration(cal.clone());
                    }
                } else if let Some(session) = &mut self.session {
                    session.set_mag_calibration(cal.clone());
                }
            }
            Action::TakeLiveSnapshot => self.take_live_snapshot(),
            Action::SaveFile { file_name, bytes } => {
                if let Some(bg) = platform::save_file(ctx, file_name, bytes.clone()) {
                    self.saving = Some(bg);
                }
            }
            Action::SaveSession => match self.session_file() {
                Some((file_name, bytes)) => {
                    self.apply_action(&Action::SaveFile { file_name, bytes }, ctx);
                }
                None => self.show_error("Nothing to save: open a recording or connect".to_owned()),
            },
            Action::Live(live) => self.apply_live_action(live, ctx),
            Action::LoadReference => self.reference_pick = platform::pick_reference_file(ctx),
            Action::ClearReference => {
                if let Some(session) = &mut self.session {
                    session.set_reference(None);
                }
            }
            Action::SetReferenceFrame(choice) => {
                if let Some(session) = &mut self.session
                    && let Some(track) = &mut session.reference
                {
                    track.set_frame(*choice, &session.recording.samples);
                    track.update(&session.orientation);
                }
            }
        }
    }

    fn poll_reference_pick(&mut self) {
        let Some(outcome) = self.reference_pick.as_ref().and_then(Background::poll) else {
            return;
        };
        self.reference_pick = None;
        match outcome {
            Outcome::Bytes { name, bytes } => self.load_reference(&name, &bytes),
            Outcome::Failed { message, .. } => {
                self.show_error(format!("Could not load the reference: {message}"));
            }
            Outcome::Recording { .. } | Outcome::Reference { .. } | Outcome::Cancelled => {}
        }
    }

    /// Take the live samples (the pipeline's history, raw magnetometer) as a recording for the
    /// Calibrate mode.
    fn take_live_snapshot(&mut self) {
        let Some(live) = &self.live else { return };
        // The old snapshot goes first (it is replaced either way): at 1 kHz a snapshot of the
        // 10-minute history is ≈ 190 MB, and two at once would double the peak.
        self.live_snapshot = None;
        let samples: Vec<_> = live.pipeline().history().iter().map(|s| s.sample).collect();
        let name = format!("live snapshot ({} samples)", samples.len());
        // The recorder's CSV and core's parser: the same recording a saved live file gives,
        // with its rate and sensor analysis (a few ms per 10,000 samples; on request only).
        let bytes = crate::live::recording_bytes(&samples, &live.source().name(), None);
        match imulab_core::formats::parse_bytes(
            &bytes,
            &imulab_core::formats::ParseOptions::default(),
        ) {
            Ok(recording) => {
                self.generation += 1;
                let taken_at_secs = self.last_time_secs;
                self.live_snapshot = Some(LiveSnapshot {
                    session: Session::new(name, recording, self.generation),
                    taken_at_secs,
                });
            }
            Err(e) => {
                // No samples yet (or none with a magnetometer): say so in the strip.
                self.live_snapshot = None;
                log::info!("live snapshot: {e}");
            }
        }
    }

    /// The strip above the Calibrate mode while live: what the calibration is computed from.
    fn live_snapshot_strip(&self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        egui::Panel::top("live_snapshot_strip").show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                ui.colored_label(egui::Color32::from_rgb(220, 60, 60), "LIVE");
                match &self.live_snapshot {
                    Some(snapshot) => {
                        let age = (self.last_time_secs - snapshot.taken_at_secs).max(0.0);
                        ui.label(format!(
                            "Calibrating a snapshot of {} live samples, taken {age:.0} s ago; \
                             \"Apply to orientation\" applies it to the live stream (and Send Cal \
                             sends it).",
                            snapshot.session.samples().len()
                        ));
                    }
                    None => {
                        ui.label("No live samples yet: tumble the device, then take a snapshot.");
                    }
                }
                if ui
                    .button(LIVE_SNAPSHOT_LABEL)
                    .on_hover_text("Fit the samples that arrived since connecting")
                    .clicked()
                {
                    actions.push(Action::TakeLiveSnapshot);
                }
            });
        });
    }

    /// The session file of what is shown: the live samples while live, else the recording
    /// (see [`crate::session_file`]). `(suggested file name, bytes)`.
    pub fn session_file(&self) -> Option<(String, Vec<u8>)> {
        use crate::session_file::{
            SESSION_FILE_SUFFIX, SESSION_FILE_VERSION, SessionMeta, StoredCalibration,
            session_bytes,
        };
        let (name, samples, calibration, time_secs) = if let Some(live) = &self.live {
            let pipeline = live.pipeline();
            let samples: Vec<_> = pipeline.history().iter().map(|s| s.sample).collect();
            (
                format!("live {}", live.source().name()),
                samples,
                pipeline.calibration_in_force().cloned(),
                0.0,
            )
        } else {
            let session = self.session.as_ref()?;
            (
                session.name.clone(),
                session.samples().to_vec(),
                session.mag_calibration.clone(),
                self.playback.time_secs,
            )
        };
        let meta = SessionMeta {
            imulab_session: SESSION_FILE_VERSION,
            recording_name: name.clone(),
            playback_time_secs: time_secs,
            calibration: calibration.as_ref().map(StoredCalibration::from),
            settings: Settings {
                playback_speed: self.playback.speed,
                looping: self.playback.looping,
                ..self.settings.clone()
            },
        };
        let stem: String = name
            .trim_end_matches(".gz")
            .trim_end_matches(".csv")
            .trim_end_matches(".imulab")
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        Some((
            format!("{stem}{SESSION_FILE_SUFFIX}"),
            session_bytes(&samples, &meta),
        ))
    }

    /// Apply a session file's session line once its samples are loaded.
    fn apply_session_meta(&mut self, meta: crate::session_file::SessionMeta) {
        let connect = self.settings.connect.clone();
        self.settings = meta.settings;
        self.settings.connect = connect;
        self.playback = self.settings.playback();
        let mut problem = None;
        if let Some(session) = &mut self.session {
            session.name = meta.recording_name;
            let calibration = match meta
                .calibration
                .as_ref()
                .map(crate::session_file::StoredCalibration::to_calibration)
            {
                Some(Ok(c)) => Some(c),
                Some(Err(e)) => {
                    problem = Some(format!("The session's calibration was not applied: {e}"));
                    None
                }
                None => None,
            };
            session.set_mag_calibration(calibration);
            let duration = session.duration_secs;
            // Reopened where it was saved, paused there (Space plays on).
            self.playback.seek(meta.playback_time_secs, duration);
            self.playback.playing = false;
        }
        if let Some(message) = problem {
            self.show_error(message);
        }
    }

    /// Live devices: connect replaces the session, close drops it, the rest is the session's.
    fn apply_live_action(&mut self, action: &crate::live::LiveAction, ctx: &egui::Context) {
        use crate::live::{LiveAction, LiveSession};
        match action {
            LiveAction::ConnectSim(config) => {
                let mut live = LiveSession::connect_sim(config);
                if let Some(old) = &self.live {
                    live.show_console = old.show_console;
                    live.show_sim_settings = old.show_sim_settings;
                }
                self.live = Some(live);
                self.live_snapshot = None;
                self.settings.mode = Mode::View;
            }
            LiveAction::Connect(request) => match LiveSession::open(request) {
                Ok(mut live) => {
                    if let Some(old) = &self.live {
                        live.show_console = old.show_console;
                    }
                    self.live = Some(live);
                    self.live_snapshot = None;
                    self.settings.mode = Mode::View;
                }
                Err(reason) => {
                    self.show_error(format!(
                        "Cannot connect to {}: {reason}",
                        request.describe()
                    ));
                }
            },
            LiveAction::Close => {
                self.live = None;
                self.live_snapshot = None;
            }
            LiveAction::StartRecording => {
                if let Some(live) = &mut self.live {
                    live.handle(action);
                    if let Some(store) = self.journal_factory.as_ref().and_then(|f| f()) {
                        live.attach_journal(store);
                    }
                    // A new recording replaces the journal an unanswered prompt offered.
                    if matches!(
                        self.restore,
                        Some(Restore::Checking(_) | Restore::Offered(..))
                    ) {
                        self.restore = match self.restore.take() {
                            Some(Restore::Offered(_, meta)) => Some(Restore::Done(restore_status(
                                "discarded",
                                &meta,
                                Some("replaced by a new recording".to_owned()),
                            ))),
                            _ => None,
                        };
                    }
                }
            }
            other => {
                let save = self.live.as_mut().and_then(|l| l.handle(other));
                if let Some((file_name, bytes)) = save {
                    self.apply_action(&Action::SaveFile { file_name, bytes }, ctx);
                }
            }
        }
    }

    fn handle_commands(&mut self, ctx: &egui::Context) {
        for command in self.bridge.take_commands() {
            let duration = self.session.as_ref().map_or(0.0, |s| s.duration_secs);
            match command {
                Command::LoadBytes { name, bytes } => self.load_bytes(name, bytes),
                Command::LoadModel { name, bytes } => self.apply_model(name, &bytes),
                Command::LoadReference { name, bytes } => self.load_reference(&name, &bytes),
                Command::SetPlaying { playing } => self.playback.playing = playing,
                Command::Seek { time_secs } => self.playback.seek(time_secs, duration),
                Command::SetSpeed { speed } => self.playback.set_speed(speed),
                Command::SetMode { name } => {
                    match Mode::ALL
                        .into_iter()
                        .find(|m| m.label().eq_ignore_ascii_case(name.trim()))
                    {
                        Some(mode) => self.settings.mode = mode,
                        None => self.show_error(format!(
                            "Unknown mode {name:?}: use Orientation, Calibrate or Learn"
                        )),
                    }
                }
                Command::Live(action) => self.apply_live_action(&action, ctx),
                Command::Restore { restore } => self.answer_restore(restore),
            }
        }
    }

    fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        // One recording at a time: the last dropped file wins.
        if let Some(file) = dropped.into_iter().last()
            && let Some(bg) = platform::load_dropped(file, ctx)
        {
            self.loading = Some(Loading::Background(bg));
        }
    }

    fn step_loading(&mut self) {
        let outcome = match self.loading.as_mut() {
            None => return,
            Some(Loading::Chunked(load)) => load.step(BYTES_PER_FRAME),
            Some(Loading::Background(bg)) => bg.poll(),
        };
        if let Some(outcome) = outcome {
            self.loading = None;
            self.handle_outcome(outcome);
        }
    }

    fn handle_outcome(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Recording {
                name,
                recording,
                session,
            } => {
                self.generation += 1;
                self.session = Some(Session::new(name.clone(), *recording, self.generation));
                self.playback.seek(0.0, 0.0);
                self.error = None;
                self.last_error = None;
                self.finish_restore(&name, Ok(()));
                match session.map(|s| *s) {
                    Some(Ok(meta)) => self.apply_session_meta(meta),
                    Some(Err(message)) => {
                        self.show_error(format!(
                            "The samples loaded, the session did not: {message}"
                        ));
                    }
                    None => {}
                }
            }
            Outcome::Bytes { name, bytes } => self.load_bytes(name, bytes),
            Outcome::Reference {
                name,
                rows,
                recording,
            } => self.handle_reference_file(name, rows, recording),
            Outcome::Failed { name, message } => {
                if let Some(name) = &name {
                    self.finish_restore(name, Err(&message));
                }
                let message = match name {
                    Some(name) => format!("Could not load {name}: {message}"),
                    None => format!("Could not load the file: {message}"),
                };
                log::warn!("{message}");
                self.error = Some(message.clone());
                self.last_error = Some(message);
            }
            Outcome::Cancelled => {}
        }
    }

    /// A dropped (or opened) orientation-only file: the reference of the loaded recording when
    /// it has sensor data; else, if the file is a recording of device orientations, that
    /// recording.
    fn handle_reference_file(
        &mut self,
        name: String,
        rows: Vec<imulab_core::formats::ReferenceSample>,
        recording: Option<Box<imulab_core::formats::Recording>>,
    ) {
        let target = self.session.as_mut().filter(|s| {
            s.samples()
                .iter()
                .any(|x| x.gyro_rad_per_s.is_some() || x.accel_m_per_s2.is_some())
        });
        let result = match target {
            Some(session) => crate::reference::ReferenceTrack::new(
                &name,
                rows,
                session.samples(),
                crate::reference::FrameChoice::Auto,
            )
            .map(|track| session.set_reference(Some(track))),
            None => {
                Err("open its recording first, then load this file as its reference".to_owned())
            }
        };
        match (result, recording) {
            (Ok(()), _) => {
                self.error = None;
            }
            (Err(_), Some(recording)) => self.handle_outcome(Outcome::Recording {
                name,
                recording,
                session: None,
            }),
            (Err(e), None) => {
                self.show_error(format!("{name} is a reference orientation: {e}"));
            }
        }
    }

    fn poll_model_pick(&mut self) {
        let Some(outcome) = self.model_pick.as_ref().and_then(Background::poll) else {
            return;
        };
        self.model_pick = None;
        match outcome {
            Outcome::Bytes { name, bytes } => self.apply_model(name, &bytes),
            Outcome::Failed { message, .. } => {
                self.show_error(format!("Could not load the model: {message}"));
            }
            Outcome::Recording { .. } | Outcome::Reference { .. } | Outcome::Cancelled => {}
        }
    }

    fn poll_saving(&mut self) {
        let Some(outcome) = self.saving.as_ref().and_then(Background::poll) else {
            return;
        };
        self.saving = None;
        if let Outcome::Failed { name, message } = outcome {
            self.show_error(format!(
                "Could not save {}: {message}",
                name.as_deref().unwrap_or("the file")
            ));
        }
    }

    fn apply_model(&mut self, name: String, bytes: &[u8]) {
        match parse_model(bytes) {
            Ok(mesh) => {
                self.device_view.set_model(mesh);
                self.model = Some(
                    StoredModel::from_bytes(&name, bytes).unwrap_or(StoredModel {
                        name,
                        obj_text: String::new(),
                    }),
                );
            }
            Err(e) => self.show_error(format!("Could not load the model {name}: {e}")),
        }
    }

    fn show_error(&mut self, message: String) {
        log::warn!("{message}");
        self.error = Some(message.clone());
        self.last_error = Some(message);
    }

    fn handle_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let Some(session) = &self.session else {
            return;
        };
        let duration = session.duration_secs;
        let step_secs = session
            .rate_hz
            .map_or(0.01, |r| 1.0 / r.max(1e-3))
            .max(1e-4);
        ctx.input(|i| {
            if i.key_pressed(egui::Key::Space) {
                self.playback.toggle(duration);
            }
            if i.key_pressed(egui::Key::ArrowRight) {
                let t = self.playback.time_secs + step_secs;
                self.playback.seek(t, duration);
            }
            if i.key_pressed(egui::Key::ArrowLeft) {
                let t = self.playback.time_secs - step_secs;
                self.playback.seek(t, duration);
            }
            if i.key_pressed(egui::Key::Home) {
                self.playback.seek(0.0, duration);
            }
            if i.key_pressed(egui::Key::End) {
                self.playback.seek(duration, duration);
            }
        });
    }

    fn apply_theme(&mut self, ctx: &egui::Context) {
        if !self.transparent_panels {
            // Panels draw no fill of their own: the frame is cleared with the panel colour
            // instead (`clear_color`). A clear is nearly free on a software rasteriser, a
            // blended fill over most of the window is not (several ms a frame on SwiftShader).
            ctx.all_styles_mut(|style| style.visuals.panel_fill = egui::Color32::TRANSPARENT);
            self.transparent_panels = true;
        }
        let on = self
            .settings
            .ui_anti_aliasing
            .enabled(self.software_renderer);
        if self.applied_anti_aliasing != Some(on) {
            ctx.tessellation_options_mut(|o| o.feathering = on);
            self.applied_anti_aliasing = Some(on);
        }
        if self.applied_dark_mode != Some(self.settings.dark_mode) {
            ctx.set_theme(if self.settings.dark_mode {
                egui::Theme::Dark
            } else {
                egui::Theme::Light
            });
            self.applied_dark_mode = Some(self.settings.dark_mode);
        }
    }

    /// The status as the embedder sees it.
    pub fn status(&self) -> Status {
        let q = self.current_earth_from_body();
        let (name, samples, rate_hz, duration_secs, warnings) = match &self.session {
            Some(s) => (
                Some(s.name.clone()),
                s.samples().len(),
                s.rate_hz,
                s.duration_secs,
                s.recording.warnings.clone(),
            ),
            None => (None, 0, None, 0.0, Vec::new()),
        };
        Status {
            file_name: name,
            samples,
            rate_hz,
            duration_secs,
            playback_time_secs: self.playback.time_secs,
            playing: self.playback.playing,
            playback_speed: self.playback.speed,
            // The canonical sign, w ≥ 0, as the readouts show it.
            quaternion_wxyz: imulab_core::rotation::quat_to_wxyz(
                &imulab_core::rotation::canonical(&q),
            ),
            loading_progress: self.loading_progress().map(|(_, f)| f),
            last_error: self.last_error.clone(),
            warnings,
            frame_count: self.frame_count,
            cpu_ms_per_frame: self.cpu_ms_per_frame,
            mode: self.settings.mode.label().to_owned(),
            live: self.live.as_ref().map(crate::live::LiveSession::status),
            reference: self
                .session
                .as_ref()
                .and_then(|s| s.reference.as_ref())
                .map(reference_status),
            restore: self.restore.as_ref().map(Restore::status),
        }
    }

    fn publish_status(&self) {
        self.bridge.publish(self.status());
    }
}

/// What the filter panel shows: the recording's job at the playback position, or the live
/// pipeline's latest state; the plots' window is `window_secs` wide.
fn filters_input(
    session: Option<&Session>,
    live: Option<&crate::live::LiveSession>,
    playback_time_secs: f64,
    window_secs: f64,
) -> panels::filters::FiltersInput {
    use panels::filters::FiltersInput;
    let window_secs = if window_secs.is_finite() {
        window_secs.clamp(1.0, 600.0)
    } else {
        10.0
    };
    if let Some(live) = live {
        let p = live.pipeline();
        let bank = p.filters();
        return FiltersInput {
            parameters: bank.parameters(),
            internals: bank.internals(),
            current: p.trace().back().copied(),
            // The last `window_secs`: full resolution, and the run's decimated overview where
            // the window reaches further back (600 s at 1 kHz).
            trace: p.plot_trace(window_secs),
            now_secs: 0.0,
            window: (-window_secs, 0.0),
            notes: bank.notes().to_vec(),
            progress: 1.0,
            device_orientation: matches!(
                p.shown_orientation(),
                crate::live::ShownOrientation::Device(_)
            ),
            true_gyro_bias_rad_per_s: live
                .source()
                .as_sim()
                .map(|sim| sim.gyro_bias_rad_per_s().into()),
        };
    }
    let Some(session) = session else {
        let bank =
            crate::orientation::FilterBank::new(&crate::orientation::FilterChoice::default());
        return FiltersInput {
            parameters: bank.parameters(),
            internals: Vec::new(),
            current: None,
            trace: Vec::new(),
            now_secs: 0.0,
            window: (0.0, window_secs),
            notes: Vec::new(),
            progress: 1.0,
            device_orientation: false,
            true_gyro_bias_rad_per_s: None,
        };
    };
    let job = &session.orientation;
    let bank = job.bank();
    let all = job.trace();
    let index = session.index_at(playback_time_secs);
    let window_secs = window_secs.min(session.duration_secs.max(1.0));
    let t0 = (playback_time_secs - 0.5 * window_secs).max(0.0);
    let t1 = t0 + window_secs;
    let start = session.start_secs;
    let i0 = all.partition_point(|p| p.time_secs - start < t0);
    let i1 = all.partition_point(|p| p.time_secs - start <= t1);
    let trace = all
        .get(i0..i1.max(i0))
        .unwrap_or_default()
        .iter()
        .map(|p| crate::orientation::TracePoint {
            time_secs: p.time_secs - start,
            ..*p
        })
        .collect();
    FiltersInput {
        parameters: bank.parameters(),
        internals: bank.internals(),
        current: all.get(index).copied(),
        trace,
        now_secs: playback_time_secs,
        window: (t0, t1),
        notes: bank.notes().to_vec(),
        progress: job.fraction(),
        device_orientation: job.has_device_orientations(),
        true_gyro_bias_rad_per_s: session.true_gyro_bias_rad_per_s,
    }
}

/// The reference and its scores as the embedder sees them.
fn reference_status(track: &crate::reference::ReferenceTrack) -> crate::bridge::ReferenceStatus {
    crate::bridge::ReferenceStatus {
        name: track.name.clone(),
        rows: track.rows(),
        samples: track.scored_samples(),
        frame: track.frame().name().to_owned(),
        rmse: track
            .scores()
            .iter()
            .filter_map(|s| {
                let e = s.errors?;
                Some(crate::bridge::ReferenceRmse {
                    filter: s.label.clone(),
                    six_d: s.six_d,
                    samples: e.samples,
                    total_deg: e.total_rms_rad.to_degrees(),
                    heading_deg: e.heading_rms_rad.to_degrees(),
                    inclination_deg: e.inclination_rms_rad.to_degrees(),
                })
            })
            .collect(),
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

/// Parse a user's OBJ model.
fn parse_model(bytes: &[u8]) -> Result<Mesh, String> {
    Mesh::from_obj_bytes(bytes).map_err(|e| e.to_string())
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

/// The magnetometer calibration the Calibrate mode fits to `session` with its default options
/// (`None` when the recording has no magnetometer or the fit fails).
pub fn default_fit(session: &Session) -> Option<imulab_core::calibration::MagCalibration> {
    use crate::calibrate::state::{FitInput, MainFit};
    let input = FitInput::from_session(session);
    if input.mag.is_empty() {
        return None;
    }
    MainFit::with_defaults(&input)
        .result
        .ok()
        .map(|report| report.calibration)
}
