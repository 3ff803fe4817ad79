//! Live devices: a transport-independent pipeline from bytes to samples, orientation, a live
//! calibration and a serial console; a simulated device; and recording to the x-io CSV layout.
//!
//! ```text
//! LiveSource::poll(now_secs)  →  bytes  →  LivePipeline::feed  →  StreamParser (core)
//!      (sim, later serial,                     │  lines it does not understand → console
//!       WebSocket, …)                          ├→ samples → bounded history (ring)
//!                                              ├→ Mahony (core), calibration in force on mag
//!                                              ├→ LiveBuffer (core), refit every N mag samples
//!                                              └→ Recorder (bounded) → x-io CSV + sidecar JSON → saved
//! ```
//!
//! Everything is driven from the frame loop with the time the app passes in (no threads, no
//! clock here), so it runs the same natively and in the browser, and tests drive time
//! themselves. Every queue is bounded: history, console, recorder, bytes per poll.

pub mod journal;
mod pipeline;
mod record;
mod sendcal;
mod session;
mod sim;
// Long runs: the decimated plot history and the soak's buffer report.
mod overview;
pub mod soak;
pub mod ui;

// Platform sources: one module per target (serial ports, sockets natively; Web Serial,
// WebSocket and the phone's sensors in the browser).
#[cfg(not(target_arch = "wasm32"))]
mod native;
#[cfg(not(target_arch = "wasm32"))]
use native as platform_sources;
#[cfg(target_arch = "wasm32")]
mod web;
#[cfg(target_arch = "wasm32")]
use web as platform_sources;

pub use pipeline::{
    BAUD_MIN_BYTES_WITHOUT_DATA, BAUD_WINDOW_BYTES, CONSOLE_LINE_MAX_CHARS, ConsoleLine,
    DEVICE_ORIENTATION_HOLD_SECS, HISTORY_MAX_SAMPLES, LivePipeline, LiveSample,
    PARTIAL_LINE_MAX_BYTES, PipelineOptions, RAW_SI_NOTE, RESTART_DETECTION_AFTER_LINES,
    ShownOrientation, USED_SEND_CAL_ECHO,
};
pub use record::{
    MAX_RECORDED_SAMPLES, ORIENTATION_HEADER, OrientationCsvReader, Recorder, format_label,
    orientation_recording_bytes, orientation_rows, recording_bytes, xio_rows,
};
pub use sendcal::{
    DEFAULT_TIMEOUT_SECS as SEND_CAL_TIMEOUT_SECS, MAX_SENDS as SEND_CAL_MAX_SENDS,
    RESEND_AFTER_SECS as SEND_CAL_RESEND_AFTER_SECS, SendCal, SendCalOptions, SendCalState,
    SendCalStatus, packet_for, packet_from_parts,
};
pub use session::LiveSession;
pub use sim::{MAX_GYRO_BIAS_DEG_PER_S, SimDevice, SimDeviceConfig, SimEcho, SimProtocol};

pub use overview::{DecimatedTrace, OVERVIEW_MAX_POINTS};
pub use pipeline::TRACE_MAX_POINTS;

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

    /// Send bytes to the device (Send Cal). Never blocks: a source queues them and writes on
    /// its own thread or task. `Err` with a reason a user can read when it cannot send (the
    /// default: a source without a way back, e.g. UDP or the phone's sensors).
    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        let _ = bytes;
        Err(format!("{} cannot send to the device", self.name()))
    }
}

/// The `poll` and `state` of a [`LiveSource`] whose bytes arrive through a `queue` field (filled
/// by the platform's reader thread or callbacks) that has `drain()` and `state()`; invoked
/// inside the trait's `impl` block, so that each queue-backed source writes only what differs.
macro_rules! queued_poll_and_state {
    () => {
        fn poll(&mut self, _now_secs: f64) -> Vec<u8> {
            self.queue.drain()
        }

        fn state(&self) -> $crate::live::SourceState {
            self.queue.state()
        }
    };
}
pub(crate) use queued_poll_and_state;

/// Serial baud rates offered in the Connect menu, bits per second (any other can be typed).
pub const BAUD_RATES: [u32; 9] = [
    9_600, 19_200, 38_400, 57_600, 115_200, 230_400, 460_800, 921_600, 1_000_000,
];

/// What to connect to. [`open_source`] opens it on the platform that runs; a request the
/// platform cannot serve gives an error that says so.
#[derive(Clone, Debug, PartialEq)]
pub enum SourceRequest {
    /// The simulated device (both builds).
    Sim(SimDeviceConfig),
    /// A serial port by path (native): `/dev/ttyACM0`, `COM3`, at `baud` bits per second.
    Serial {
        /// Port path or name.
        port: String,
        /// Bits per second.
        baud: u32,
    },
    /// Web Serial (browser, Chrome/Edge): the browser's port picker, then open at `baud`.
    WebSerial {
        /// Bits per second.
        baud: u32,
    },
    /// A WebSocket client (both builds): text or binary messages carry the byte stream.
    WebSocket {
        /// `ws://host:port/path` (or `wss://` in the browser).
        url: String,
    },
    /// Listen for UDP datagrams carrying the byte stream (native), on all interfaces.
    Udp {
        /// Local port.
        port: u16,
    },
    /// The phone's or laptop's own motion sensors (browser: `DeviceMotion` and the Generic
    /// Sensor API where present).
    DeviceSensors,
}

impl SourceRequest {
    /// A short description for messages: `serial /dev/ttyACM0 at 115200 baud`.
    pub fn describe(&self) -> String {
        match self {
            Self::Sim(c) => format!("simulated device ({:.0} Hz)", c.rate_hz),
            Self::Serial { port, baud } => format!("serial {port} at {baud} baud"),
            Self::WebSerial { baud } => format!("Web Serial at {baud} baud"),
            Self::WebSocket { url } => format!("WebSocket {url}"),
            Self::Udp { port } => format!("UDP port {port}"),
            Self::DeviceSensors => "this device's sensors".to_owned(),
        }
    }
}

/// Which kinds of [`SourceRequest`] this build can open (the Connect menu greys out the rest
/// and says why).
#[expect(
    clippy::struct_excessive_bools,
    reason = "independent capabilities of a platform, not a state machine"
)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Availability {
    /// Native serial ports.
    pub serial: bool,
    /// Web Serial (the browser has `navigator.serial`).
    pub web_serial: bool,
    /// WebSocket client.
    pub websocket: bool,
    /// UDP listener.
    pub udp: bool,
    /// The device's own motion sensors.
    pub device_sensors: bool,
}

/// What this build (and browser) can open.
pub fn availability() -> Availability {
    platform_sources::availability()
}

/// Serial ports to offer (native; empty in the browser, where the browser picks the port).
/// Each is `(path, description)`, e.g. `("/dev/ttyACM0", "USB ACM: Teensyduino")`.
pub fn list_serial_ports() -> Vec<(String, String)> {
    platform_sources::list_serial_ports()
}

/// Open a source. Opening never blocks: a source that needs time (a browser permission
/// prompt, a TCP handshake) starts in [`SourceState::Connecting`].
///
/// # Errors
/// A reason a user can read: the port does not exist, permission denied, the platform has
/// no such source, a malformed URL.
pub fn open_source(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    match request {
        SourceRequest::Sim(config) => Ok(Box::new(SimDevice::new(config))),
        other => platform_sources::open(other),
    }
}

/// Reopen a source after an unplug or a disconnect ([`LiveAction::Reconnect`]): like
/// [`open_source`], except that Web Serial reuses the port the user granted before
/// (`navigator.serial.getPorts()`), with no new permission prompt.
///
/// # Errors
/// As [`open_source`].
pub fn reopen_source(request: &SourceRequest) -> Result<Box<dyn LiveSource>, String> {
    match request {
        SourceRequest::Sim(config) => Ok(Box::new(SimDevice::new(config))),
        other => platform_sources::reopen(other),
    }
}

/// What the live UI asks the app to do (carried by `panels::Action::Live`).
#[derive(Clone, Debug, PartialEq)]
pub enum LiveAction {
    /// Connect the simulated device with this configuration (replacing any live source).
    ConnectSim(SimDeviceConfig),
    /// Connect a source (replacing any live source).
    Connect(SourceRequest),
    /// Reopen the last source after an unplug or a disconnect, keeping the session: the
    /// samples, calibration buffer and any running recording carry on.
    Reconnect,
    /// Send the calibration in force to the device (`MotionCal`'s 68-byte packet) and wait for
    /// its `Cal1:`/`Cal2:` echo.
    SendCal,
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
    /// Samples of the running recording already written through to the journal (`None`: no
    /// recording, or no journal on this platform; see [`journal`]).
    pub journal_samples: Option<usize>,
    /// Why the journal's last write failed, if it did.
    pub journal_error: Option<String>,
    /// The latest Send Cal, if any: `{"state":"waiting"|"confirmed"|"not_confirmed",
    /// "reason":…, "sends":n, "hard_iron_ut":[…]}`.
    pub send_cal: Option<SendCalStatus>,
    /// A wrong-baud-rate suggestion for the user, when the bytes look like one (serial
    /// sources only), e.g. `Looks like a wrong baud rate …: try 9600, 19200, 4800.`
    pub baud_hint: Option<String>,
    /// Where `quaternion_wxyz` comes from: `"none"`, `"fused"` or `"device"` (the device's own
    /// orientation, not fused).
    pub orientation_source: &'static str,
    /// Orientations the device reported itself since connecting.
    pub device_orientations: u64,
}
