//! The bridge between the app and its embedder: the web page's `window.imulab` API (see
//! `web/`) and tests. The embedder sends [`Command`]s; the app publishes a [`Status`] every frame.
//!
//! Thread-safe and cheap to clone; the app owns one and hands clones to the embedder.

use std::sync::{Arc, Mutex, PoisonError};

/// What the app reports about itself, as `window.imulab.status()` returns it (serialised to JSON
/// with these field names).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Status {
    /// Name of the loaded recording (the embedded demo has a name too).
    pub file_name: Option<String>,
    /// Number of samples in the loaded recording.
    pub samples: usize,
    /// Estimated sample rate of the loaded recording, Hz.
    pub rate_hz: Option<f64>,
    /// Duration of the loaded recording, seconds.
    pub duration_secs: f64,
    /// Current playback position, seconds from the start of the recording.
    pub playback_time_secs: f64,
    /// Whether playback is running.
    pub playing: bool,
    /// Playback speed factor (1.0 = real time).
    pub playback_speed: f64,
    /// Current orientation `earth_from_body` (NED), Hamilton, scalar first `[w, x, y, z]`, with
    /// the canonical sign `w ≥ 0` (NXP Sensor Fusion user guide, section 10.2, Eqn. 16: `−q` is the
    /// same rotation).
    pub quaternion_wxyz: [f64; 4],
    /// Fraction of a file being loaded, `None` when nothing is loading.
    pub loading_progress: Option<f64>,
    /// The last error shown to the user (a load that failed, …), `None` if none.
    pub last_error: Option<String>,
    /// Warnings from the last load (unit inference, skipped lines, …).
    pub warnings: Vec<String>,
    /// Frames the app has drawn since start (lets a test measure frame rate).
    pub frame_count: u64,
    /// CPU time of the last frame in the app and egui (layout + tessellation), milliseconds, as
    /// eframe measures it (`None` before the first frame and in tests). Frame time beyond this
    /// is painting and the browser/compositor.
    pub cpu_ms_per_frame: Option<f64>,
    /// The mode shown: `"Orientation"`, `"Calibrate"` or `"Learn"`.
    pub mode: String,
    /// The live device session, when one is open (`None`: recordings only).
    pub live: Option<crate::live::LiveStatus>,
    /// The reference orientation beside the recording and the filters' scores, if loaded.
    pub reference: Option<ReferenceStatus>,
    /// An unfinished live-recording journal from an earlier run and what became of it (`None`:
    /// there was none, or the platform keeps none). See [`crate::live::journal`].
    pub restore: Option<RestoreStatus>,
    /// The latest notice shown to the user above the playback bar: where a saved file went
    /// (`Saved to /path/file.csv` natively, `Downloaded as file.csv` in the browser) or why it
    /// was not saved (`Could not save …`); `None` before the first.
    pub last_message: Option<String>,
}

/// The restore prompt in the [`Status`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct RestoreStatus {
    /// `"checking"` (the store is looking), `"offered"` (the prompt is shown), `"loading"`,
    /// `"restored"`, `"discarded"` or `"failed"` (see `message`).
    pub state: String,
    /// The journal's source.
    pub source: String,
    /// Samples (or device orientations) in the journal.
    pub samples: usize,
    /// Seconds between its first and last sample.
    pub duration_secs: f64,
    /// When the recording started, milliseconds since the Unix epoch.
    pub started_unix_ms: f64,
    /// The name the restored recording has (`"restored live recording (…)"`).
    pub name: String,
    /// Where the restored journal was kept (natively), or why restoring failed.
    pub message: Option<String>,
}

/// The reference orientation in the [`Status`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ReferenceStatus {
    /// The reference's name (file name, or the demo's simulator truth).
    pub name: String,
    /// Rows of the reference file.
    pub rows: usize,
    /// Samples of the recording scored (with a reference, in the movement phase if marked).
    pub samples: usize,
    /// The earth frame its quaternions are taken in (`"ned"`, `"enu"`, `"nwu"`).
    pub frame: String,
    /// RMS errors per running filter, primary first.
    pub rmse: Vec<ReferenceRmse>,
}

/// One filter's RMS errors against the reference (BROAD's metrics), degrees.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct ReferenceRmse {
    /// The filter's label.
    pub filter: String,
    /// Scored as 6D (a constant heading offset removed).
    pub six_d: bool,
    /// Samples scored so far.
    pub samples: usize,
    /// RMS total error, degrees.
    pub total_deg: f64,
    /// RMS heading error, degrees.
    pub heading_deg: f64,
    /// RMS inclination error, degrees.
    pub inclination_deg: f64,
}

/// Where the frame's layout went wrong, as `window.imulab.layoutReport()` returns it: made only
/// when asked for ([`Bridge::request_layout_report`]), after the frame it was asked in.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LayoutReport {
    /// The frame the report describes (compare with [`Status::frame_count`]).
    pub frame: u64,
    /// The window's content rectangle, points `[left, top, right, bottom]`.
    pub window: [f32; 4],
    /// The screen class the layout was made for: `"phone"`, `"tablet"` or `"desktop"`.
    pub screen: String,
    /// The top-level panels drawn (the app's own, by name).
    pub panels: Vec<LayoutItem>,
    /// The labels painted into the 3D views (their header lines, the labels anchored in 3D),
    /// by what they say: checked like the widgets' text.
    pub labels: Vec<LayoutItem>,
    /// What is wrong: a panel outside the window or over another, text outside the window or
    /// cut off at the side of what holds it. Empty when the layout is sound.
    pub problems: Vec<LayoutItem>,
}

/// One rectangle of a [`LayoutReport`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LayoutItem {
    /// What it is (a panel's name, or the problem with the text it shows).
    pub what: String,
    /// Its rectangle, points `[left, top, right, bottom]`.
    pub rect: [f32; 4],
}

/// A request from the embedder to the app, handled at the start of the next frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Load a recording from bytes, as if the user had dropped a file with this name.
    LoadBytes {
        /// File name shown to the user (used only as a hint, never for format detection).
        name: String,
        /// The file's bytes (plain or gzip).
        bytes: Vec<u8>,
    },
    /// Use a reference orientation file (BROAD's truth, an orientation CSV) beside the loaded
    /// recording; a failure shows in [`Status::last_error`].
    LoadReference {
        /// File name shown.
        name: String,
        /// The file's bytes (plain or gzip).
        bytes: Vec<u8>,
    },
    /// Use a Wavefront OBJ file as the device model (persisted like one opened from the menu).
    LoadModel {
        /// File name shown in the Model menu.
        name: String,
        /// The OBJ file's bytes.
        bytes: Vec<u8>,
    },
    /// Start or pause playback.
    SetPlaying {
        /// `true` to play.
        playing: bool,
    },
    /// Jump to a playback position (clamped to the recording).
    Seek {
        /// Seconds from the start of the recording.
        time_secs: f64,
    },
    /// Set the playback speed (clamped to 0.1–10).
    SetSpeed {
        /// Speed factor, 1.0 = real time.
        speed: f64,
    },
    /// Show a mode, by its top-bar name (`"Orientation"`, `"Calibrate"`, `"Learn"`, any case);
    /// an unknown name is an error in the status, not a panic.
    SetMode {
        /// The mode's name.
        name: String,
    },
    /// A live-device request, as from the Connect menu or the live status bar:
    /// [`crate::live::LiveAction::Connect`] (a failure to open shows in
    /// [`Status::last_error`]; later failures in `live.state`), `SendCal`, `Disconnect`, …
    Live(crate::live::LiveAction),
    /// Answer the restore prompt: `true` restores the unfinished journal as a recording,
    /// `false` discards it (ignored when no prompt is shown).
    Restore {
        /// Restore (`true`) or discard.
        restore: bool,
    },
}

#[derive(Default)]
struct Shared {
    status: Status,
    inbox: Vec<Command>,
    layout_requested: bool,
    layout: Option<LayoutReport>,
}

/// Shared handle between the app and its embedder.
#[derive(Clone, Default)]
pub struct Bridge {
    shared: Arc<Mutex<Shared>>,
}

impl Bridge {
    /// The latest status the app published.
    pub fn status(&self) -> Status {
        self.lock().status.clone()
    }

    /// Queue a command for the app.
    pub fn send(&self, command: Command) {
        self.lock().inbox.push(command);
    }

    /// App side: take all queued commands.
    pub fn take_commands(&self) -> Vec<Command> {
        std::mem::take(&mut self.lock().inbox)
    }

    /// App side: publish the current status.
    pub fn publish(&self, status: Status) {
        self.lock().status = status;
    }

    /// Ask for a [`LayoutReport`] of the next frame (the app makes none unless asked).
    pub fn request_layout_report(&self) {
        self.lock().layout_requested = true;
    }

    /// The last [`LayoutReport`] made, if any was asked for.
    pub fn layout_report(&self) -> Option<LayoutReport> {
        self.lock().layout.clone()
    }

    /// App side: whether a layout report is wanted (clears the request).
    pub fn take_layout_request(&self) -> bool {
        std::mem::take(&mut self.lock().layout_requested)
    }

    /// App side: publish a layout report.
    pub fn publish_layout_report(&self, report: LayoutReport) {
        self.lock().layout = Some(report);
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Shared> {
        // A panic while holding the lock cannot leave `Shared` half-written (plain assignments),
        // so a poisoned lock is still safe to use.
        self.shared.lock().unwrap_or_else(PoisonError::into_inner)
    }
}
