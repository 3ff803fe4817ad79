//! Recording formats: bytes in, samples out. Never paths.
//!
//! Owned by the formats work of issue 2. The public surface other crates rely on:
//! [`ImuSample`], [`Recording`], [`ParseOptions`], [`parse_bytes`] and [`StreamParser`].

mod sample;
pub mod write;

pub use sample::{ImuSample, Sensors};

use thiserror::Error;

/// Which layout a recording was detected as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FormatKind {
    /// x-io's CSV layout (`Time (s),Gyroscope X (deg/s),…`).
    XioCsv,
    /// A CSV with a header of common column names.
    GenericCsv,
    /// Headerless `x,y,z` magnetometer dump.
    MagXyz,
    /// MotionCal / Adafruit_Sensor_Calibration serial lines (`Raw:` / `Uni:`).
    MotionCal,
}

/// Options for parsing. `Default` detects everything from the content.
#[derive(Clone, Debug, Default)]
pub struct ParseOptions {}

/// A whole parsed recording.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Detected format.
    pub format: FormatKind,
    /// The samples in file order, in SI units.
    pub samples: Vec<ImuSample>,
    /// Which sensors the recording has.
    pub sensors: Sensors,
    /// Estimated sample rate, if timestamps allow it.
    pub rate_hz: Option<f64>,
    /// Warnings, each naming line (and column where it applies).
    pub warnings: Vec<String>,
}

/// Why a recording could not be read at all.
#[derive(Debug, Error)]
pub enum ParseError {
    /// No samples at all.
    #[error("no samples found")]
    Empty,
}

/// Parse a whole file's bytes (plain text or gzip), detecting the format from the content.
pub fn parse_bytes(_bytes: &[u8], _options: &ParseOptions) -> Result<Recording, ParseError> {
    Err(ParseError::Empty)
}
