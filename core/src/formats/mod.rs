//! Recording formats: bytes in, samples out. Never paths, never the file name.
//!
//! # Conventions
//! - Input is bytes (plain text or gzip, detected from the `1f 8b` magic), fed whole to
//!   [`parse_bytes`] or in chunks of any size to a [`StreamParser`]; both give the same samples.
//!   Text is ASCII / UTF-8, or UTF-16 told by its byte-order mark (FF FE, FE FF), which is
//!   transcoded to UTF-8 first (UTF-16 without the mark is [`ParseError::Utf16`]).
//! - The format is detected from the content: a header naming sensor columns (x-io's layout or
//!   generic names), headerless `x,y,z` rows (a magnetometer dump), or `MotionCal` `Raw:`/`Uni:`
//!   serial lines among other log text, x-IMU3 ASCII messages (`I,…`, `M,…`, `Q,…`), Adafruit
//!   AHRS viewer lines (`Orientation:`, `Quaternion:`). See [`FormatKind`].
//! - Orientations a device computes itself (x-IMU3 `Q`/`R`/`A`/`L`/`E` messages, Adafruit
//!   lines) are not samples: they come out separately as [`DeviceOrientation`]s
//!   (`earth_from_body`, NED; [`orientation`] gives each protocol's frame and how it is
//!   converted), through [`StreamParser::take_orientations`] and [`Recording::orientations`].
//! - [`StreamParser::lines_understood`] counts the lines used as data or header, so a live
//!   caller can show the others (log text, notifications) in a console.
//! - [`diagnose_baud`] looks at raw serial bytes for the signature of a wrong baud rate.
//! - Samples are [`ImuSample`]s in SI: time in s, gyroscope in rad/s, accelerometer in m/s² of
//!   specific force (+1 g up at rest), magnetometer in µT — except a magnetometer of unknown
//!   unit, which is kept unscaled ([`units::MagUnit::Unscaled`], reported in
//!   [`Recording::units`] and by [`Recording::mag_is_scaled`]).
//! - Units come from the header where it states them, else from [`ParseOptions`], else they
//!   are inferred from the magnitudes of the first 4096 rows; every inference is reported as a
//!   warning and in [`Recording::units`], never silent.
//! - Lines and columns in messages are 1-based, counted in the (decompressed) text.
//! - Nothing here panics on any input; problems that leave no samples are a [`ParseError`],
//!   others are warnings (the first 20 of each kind, then a count) and what can be read is kept.
//!
//! # Example
//! ```
//! use imulab_core::formats::{FormatKind, ParseOptions, StreamParser, parse_bytes};
//!
//! let csv = b"Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)\n\
//!             0,0,0,90\n0.01,0,0,90\n0.02,0,0,90\n";
//! let rec = parse_bytes(csv, &ParseOptions::default())?;
//! assert_eq!(rec.format, FormatKind::XioCsv);
//! assert_eq!(rec.samples.len(), 3);
//! let wz = rec.samples[0].gyro_rad_per_s.map(|w| w.z);
//! assert!((wz.unwrap_or(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
//! assert!((rec.rate_hz().unwrap_or(0.0) - 100.0).abs() < 1e-9);
//!
//! // The same bytes in chunks of any size, taking samples as they complete.
//! let mut parser = StreamParser::new(ParseOptions::default());
//! let mut live = Vec::new();
//! for chunk in csv.chunks(7) {
//!     parser.feed(chunk);
//!     live.extend(parser.take_samples());
//! }
//! let rest = parser.into_recording()?;
//! live.extend(rest.samples);
//! assert_eq!(live, rec.samples);
//! let json = rec.summary(); // serde::Serialize: what `imulab info` prints
//! assert_eq!(json.samples, 3);
//! # Ok::<(), imulab_core::formats::ParseError>(())
//! ```

// Every byte of every file reaches these modules: no indexing, which could panic on a hostile
// file; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

mod analysis;
pub mod baud;
mod header;
mod number;
pub mod numfmt;
pub mod orientation;
mod parser;
pub mod reference;
mod sample;
mod stream;
pub mod units;
mod warnings;
pub mod write;

pub use analysis::{
    AxisStats, Gap, HoldInfo, HoldReport, SensorStats, Summary, TimeSource, Timing,
};
pub use baud::{BaudDiagnosis, BaudVerdict, diagnose_baud};
pub use orientation::{DeviceOrientation, OrientationSource};
pub use reference::{ReferenceError, ReferenceSample, align_reference, parse_reference};
pub use sample::{ImuSample, Sensors};
pub use stream::StreamParser;
pub use units::{AccelUnit, GyroUnit, MagUnit, TimeUnit, UnitNote, UnitSource, UnitsReport};

use thiserror::Error;

/// Rate assumed for formats without timestamps when [`ParseOptions::assumed_rate_hz`] is not
/// given, Hz (`MotionCal`'s own `SENSORFS`).
pub const DEFAULT_ASSUMED_RATE_HZ: f64 = 100.0;

/// Default cap on the length of one line, bytes. Longer lines are skipped with a warning.
pub const DEFAULT_MAX_LINE_BYTES: usize = 64 * 1024;

/// Default number of warnings of each kind kept in full (the rest are counted).
pub const DEFAULT_MAX_WARNINGS_PER_KIND: usize = 20;

/// Which layout a recording was detected as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FormatKind {
    /// x-io's CSV layout (`Time (s),Gyroscope X (deg/s),…`), including x-IMU3 GUI files
    /// (`Timestamp (us),…`, `Inertial.csv`, `Magnetometer.csv`), with any subset of sensors
    /// and extra columns.
    XioCsv,
    /// A CSV with a header of common column names (`t`, `ax`, `gyro_x [rad/s]`, …), any of
    /// `,` `;` tab or space as delimiter.
    GenericCsv,
    /// Headerless `x,y,z` magnetometer dump (unit unknown unless given in the options).
    MagXyz,
    /// `MotionCal` / `Adafruit_Sensor_Calibration` serial lines (`Raw:` / `Uni:`), possibly
    /// with Adafruit `Orientation:` / `Quaternion:` lines among them.
    MotionCal,
    /// x-IMU3 ASCII data messages (`I,<us>,gx,gy,gz,ax,ay,az`, `M,…`, `Q,…`, …).
    XImu3Ascii,
    /// Adafruit AHRS viewer lines only (`Orientation: heading, pitch, roll`, `Quaternion: w, x,
    /// y, z`): an orientation-only device.
    AdafruitAhrs,
}

/// Options for parsing. `Default` detects everything from the content.
///
/// Units given here apply where the file does not state its own (a header's unit wins; a
/// disagreement is reported as a warning).
#[derive(Clone, Debug)]
pub struct ParseOptions {
    /// Gyroscope unit when the header does not say.
    pub gyro_unit: Option<GyroUnit>,
    /// Accelerometer unit when the header does not say.
    pub accel_unit: Option<AccelUnit>,
    /// Magnetometer unit when the header does not say (also for headerless x,y,z dumps).
    pub mag_unit: Option<MagUnit>,
    /// Time-column unit when the header does not say.
    pub time_unit: Option<TimeUnit>,
    /// Sample rate for formats without timestamps, Hz (default
    /// [`DEFAULT_ASSUMED_RATE_HZ`]).
    pub assumed_rate_hz: Option<f64>,
    /// Longest line accepted, bytes (default [`DEFAULT_MAX_LINE_BYTES`]; at least 64).
    pub max_line_bytes: usize,
    /// Warnings of each kind kept in full (default [`DEFAULT_MAX_WARNINGS_PER_KIND`]).
    pub max_warnings_per_kind: usize,
    /// A live stream (a serial port, a socket), which a reader may join at any line and must
    /// show without delay (default `false`, a file). Live, a CSV header without units infers
    /// them from the first [`LIVE_INFER_ROWS`] rows instead of 4096; headerless rows of 9 or
    /// 10 numbers (the header printed before the reader connected) are read in x-io's column
    /// order, `[time,] gyroscope x y z, accelerometer x y z, magnetometer x y z`, units from
    /// their magnitudes; and a stream is taken for an `x,y,z` magnetometer dump only after
    /// [`LIVE_XYZ_ROWS`] rows of three numbers in a row (one such line, a row cut where the
    /// reader joined, is not enough).
    pub live: bool,
}

/// Rows a live CSV without units in its header waits for before its units are inferred
/// (2 s at 100 Hz); see [`ParseOptions::live`].
pub const LIVE_INFER_ROWS: usize = 200;

/// Consecutive rows of three numbers that make a live stream an `x,y,z` dump; see
/// [`ParseOptions::live`].
pub const LIVE_XYZ_ROWS: usize = 5;

impl Default for ParseOptions {
    fn default() -> Self {
        Self {
            gyro_unit: None,
            accel_unit: None,
            mag_unit: None,
            time_unit: None,
            assumed_rate_hz: None,
            max_line_bytes: DEFAULT_MAX_LINE_BYTES,
            max_warnings_per_kind: DEFAULT_MAX_WARNINGS_PER_KIND,
            live: false,
        }
    }
}

/// A whole parsed recording.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Detected format.
    pub format: FormatKind,
    /// The samples in file order, in SI units (see the module conventions).
    pub samples: Vec<ImuSample>,
    /// Orientations the device reported itself, in file order (empty for most formats).
    pub orientations: Vec<DeviceOrientation>,
    /// Which sensors the recording has.
    pub sensors: Sensors,
    /// Source units per sensor and how each was determined.
    pub units: UnitsReport,
    /// Sample rate, gaps and time-order analysis.
    pub timing: Timing,
    /// Sample-and-hold detection per sensor.
    pub sample_and_hold: HoldReport,
    /// Warnings, each naming line (and column where it applies); the first
    /// [`ParseOptions::max_warnings_per_kind`] of each kind, then one line with the count.
    pub warnings: Vec<String>,
    /// Total number of warnings, including those not listed.
    pub warnings_total: u64,
    /// Whether the input was gzip-compressed.
    pub compressed: bool,
}

impl Recording {
    /// Estimated sample rate, Hz (from the timestamps; the assumed rate when there are none,
    /// see [`Timing::source`]).
    pub fn rate_hz(&self) -> Option<f64> {
        self.timing.rate_hz
    }

    /// Time from the first to the last sample, s (`None` with fewer than two samples).
    pub fn duration_secs(&self) -> Option<f64> {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) if self.samples.len() > 1 => Some(b.time_secs - a.time_secs),
            _ => None,
        }
    }

    /// False when the magnetometer's unit is unknown and its values are unscaled counts rather
    /// than µT (true when there is no magnetometer).
    pub fn mag_is_scaled(&self) -> bool {
        self.units
            .mag
            .as_ref()
            .is_none_or(|n| n.source_unit != MagUnit::Unscaled.label())
    }

    /// The summary `imulab info` prints as JSON (serialise it with serde).
    pub fn summary(&self) -> Summary {
        analysis::summary(self)
    }
}

/// Why a recording could not be read at all.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ParseError {
    /// No bytes, or only blank lines.
    #[error("empty input: no data")]
    Empty,
    /// The content is binary, not a text recording.
    #[error("not a text recording: binary data (from line {line})")]
    Binary {
        /// First line (1-based) that looked binary.
        line: u64,
    },
    /// No known format could be recognised.
    #[error("unrecognised format at line {line}: {reason}")]
    UnknownFormat {
        /// Line (1-based) where detection gave up.
        line: u64,
        /// What was looked for and not found.
        reason: String,
    },
    /// The format was recognised but not one sample could be read.
    #[error("no samples could be read ({format:?}): {reason}")]
    NoSamples {
        /// The detected format.
        format: FormatKind,
        /// The first problem met.
        reason: String,
    },
    /// UTF-16 text without a byte-order mark (told by NUL bytes between ASCII characters):
    /// recordings are read as ASCII / UTF-8, or as UTF-16 when it starts with its byte-order
    /// mark (FF FE or FE FF, as Excel's "Unicode text" does), which is transcoded.
    #[error(
        "the file is UTF-16 text ({encoding}); imulab reads ASCII or UTF-8 text, or UTF-16 with \
         a byte-order mark: save it as UTF-8"
    )]
    Utf16 {
        /// How it was told: `no byte-order mark, NUL bytes between ASCII characters`.
        encoding: &'static str,
    },
    /// A line longer than [`ParseOptions::max_line_bytes`] before any data: not a recording
    /// (the parser gives up there rather than read on).
    #[error(
        "line {line} is longer than the {limit_bytes}-byte line limit before any data: not a \
         line-based recording"
    )]
    LineTooLong {
        /// The line (1-based).
        line: u64,
        /// The limit, bytes.
        limit_bytes: usize,
    },
    /// The gzip stream is corrupt before any data could be decompressed.
    #[error("corrupt gzip data: {message}")]
    Gzip {
        /// The decoder's message.
        message: String,
    },
}

/// Parse one numeric field (ASCII bytes, no surrounding spaces) to exactly the `f64` that
/// `str::parse::<f64>` gives, through a fast path for plain decimals. `None` when it is not a
/// number.
pub fn parse_number(field: &[u8]) -> Option<f64> {
    number::parse_field(field)
}

/// Parse a whole file's bytes (plain text or gzip), detecting the format from the content.
/// The same as feeding all bytes to one [`StreamParser`].
pub fn parse_bytes(bytes: &[u8], options: &ParseOptions) -> Result<Recording, ParseError> {
    let mut parser = StreamParser::new(options.clone());
    parser.feed(bytes);
    parser.into_recording()
}
