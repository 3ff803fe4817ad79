//! Live devices (issue 5, first slice): a transport-independent pipeline from bytes to
//! samples, orientation, a live calibration and a serial console; a simulated device; and
//! recording to the x-io CSV layout.
//!
//! ```text
//! LiveSource::poll(now_secs)  →  bytes  →  LivePipeline::feed  →  StreamParser (core)
//!      (sim, later serial,                     │  lines it does not understand → console
//!       WebSocket, …)                          ├→ samples → bounded history (ring)
//!                                              ├→ Mahony (core), calibration in force on mag
//!                                              ├→ LiveBuffer (core), refit every N mag samples
//!                                              └→ Recorder (bounded) → x-io CSV → SaveFile
//! ```
//!
//! Everything is driven from the frame loop with the time the app passes in (no threads, no
//! clock here), so it runs the same natively and in the browser, and tests drive time
//! themselves. Every queue is bounded: history, console, recorder, bytes per poll.

mod pipeline;
mod record;
mod session;
mod sim;
pub mod ui;

pub use pipeline::{
    CONSOLE_LINE_MAX_CHARS, ConsoleLine, HISTORY_MAX_SAMPLES, LivePipeline, LiveSample,
    PipelineOptions,
};
pub use record::{MAX_RECORDED_SAMPLES, Recorder, recording_bytes};
pub use session::LiveSession;
pub use sim::{SimDevice, SimDeviceConfig, SimProtocol};

/// Most bytes a source hands over in one poll (a frame): 256 KiB, about 4 s of a 1 kHz
/// `Raw:` stream; a source keeps the rest for the next poll (or drops it, and says so).
pub const MAX_BYTES_PER_POLL: usize = 256 * 1024;

/// Where a live source is.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "state", content = "reason")]
pub enum SourceState {
    /// Opening (a port, a socket), or waiting for the first poll.
    Connecting,
    /// Bytes are flowing (or may flow).
    Streaming,
    /// Closed; the reason is shown to the user ("disconnected by the user", "device unplugged").
    Disconnected(String),
}

impl SourceState {
    /// A short label for the status line.
    pub fn label(&self) -> String {
        match self {
            Self::Connecting => "connecting".to_owned(),
            Self::Streaming => "streaming".to_owned(),
            Self::Disconnected(reason) => format!("disconnected: {reason}"),
        }
    }
}

/// A source of live bytes: a simulated device, later a serial port, a WebSocket, …
///
/// The app polls it once a frame with its own clock; a source never blocks and returns at most
/// [`MAX_BYTES_PER_POLL`] bytes per poll.
pub trait LiveSource {
    /// Name for the status line, e.g. `Simulated device (100 Hz, MotionCal Raw:)`.
    fn name(&self) -> String;

    /// The bytes that arrived since the last poll. `now_secs` is the app's clock, seconds
    /// (any origin; only differences matter).
    fn poll(&mut self, now_secs: f64) -> Vec<u8>;

    /// Where the source is.
    fn state(&self) -> SourceState;

    /// Close the source (idempotent); its state becomes [`SourceState::Disconnected`].
    fn disconnect(&mut self, reason: &str);

    /// The rate to assume for protocols without timestamps (`MotionCal` lines), Hz, when the
    /// source knows it (the simulator does); `None`: the parser's default.
    fn nominal_rate_hz(&self) -> Option<f64> {
        None
    }

    /// The simulator behind a simulated source (its truth, for tests and the UI).
    fn as_sim(&self) -> Option<&SimDevice> {
        None
    }
}

/// What the live UI asks the app to do (carried by `panels::Action::Live`).
#[derive(Clone, Debug, PartialEq)]
pub enum LiveAction {
    /// Connect the simulated device with this configuration (replacing any live source).
    ConnectSim(SimDeviceConfig),
    /// Close the live source (its samples stay visible until the next connect).
    Disconnect,
    /// Leave live mode: the Orientation mode shows the loaded recording again.
    Close,
    /// Start recording the live samples.
    StartRecording,
    /// Stop recording and save the x-io CSV.
    StopRecording,
    /// Show or hide the serial console.
    ToggleConsole,
    /// Clear the serial console.
    ClearConsole,
}

/// The live part of the bridge status (`window.imulab.status().live`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LiveStatus {
    /// The source's name.
    pub source: String,
    /// Where the source is.
    pub state: SourceState,
    /// Samples parsed since connecting.
    pub samples: u64,
    /// Measured arrival rate over the last seconds, Hz.
    pub rate_hz: Option<f64>,
    /// Latest orientation `earth_from_body` (NED), scalar first `[w, x, y, z]`, `w ≥ 0`.
    pub quaternion_wxyz: [f64; 4],
    /// Readings in the live calibration buffer.
    pub buffer_points: usize,
    /// Hard iron of the live calibration, µT (`None` until a fit is accepted).
    pub hard_iron_ut: Option<[f64; 3]>,
    /// Fit error of the live calibration, percent.
    pub fit_error_percent: Option<f64>,
    /// Lines the parser did not understand (all seen; the console keeps the latest).
    pub unknown_lines: u64,
    /// Whether a recording is running, and its length in samples.
    pub recording_samples: Option<usize>,
}
