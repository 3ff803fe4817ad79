//! Saved sessions (the file "Save session" writes) and the sidecar JSON beside every CSV file
//! imulab writes.
//!
//! **The sidecar.** imulab's CSV files (a live recording, `imulab record`'s file, a saved
//! session) are plain x-io CSV: the header on line 1, one sample a row, so pandas, numpy and
//! x-io's tools read them as they are. What imulab knows beside the samples (the source, the
//! magnetometer calibration in force, a saved session's playback position and settings) goes
//! into `FILE.csv.json` beside `FILE.csv` ([`Sidecar`], [`sidecar_name`]). The app reads it back
//! when it opens the CSV: natively from beside the file; in the browser when both files are
//! opened or dropped together. Without its sidecar the CSV still opens, raw.
//!
//! **Saved sessions.** The CSV is the samples; the sidecar's `session` is [`SavedSessionMeta`].
//! Older session files carried the JSON in a first line [`SAVED_SESSION_LINE_PREFIX`]`{json}`;
//! they still open (core's parser skips `# imulab …` lines and [`SavedSessionSniffer`] picks the
//! JSON up). The magnetometer columns stay raw; the calibration is in the JSON
//! (`m_cal = soft_iron · (m_raw − hard_iron)`, µT).

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use imulab_core::calibration::{FitModel, MagCalibration};
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use nalgebra::{Matrix3, Vector3};

use crate::settings::Settings;

/// The first line of an older session file started with this, then the JSON (still read).
pub const SAVED_SESSION_LINE_PREFIX: &str = "# imulab session ";

/// The version written in [`SavedSessionMeta::imulab_session`]; files of a newer version are
/// refused with a message (older versions are read).
pub const SAVED_SESSION_VERSION: u32 = 1;

/// Suggested file name suffix (it is a CSV file).
pub const SAVED_SESSION_SUFFIX: &str = ".imulab.csv";

/// Longest session line read, bytes (settings and a calibration are a few kilobytes).
const MAX_SAVED_SESSION_LINE_BYTES: usize = 256 * 1024;

/// What a session file records besides the samples.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedSessionMeta {
    /// File format version ([`SAVED_SESSION_VERSION`]).
    pub imulab_session: u32,
    /// The recording's name when it was saved (shown instead of the session file's name).
    pub recording_name: String,
    /// Playback position, seconds from the start of the recording.
    pub playback_time_secs: f64,
    /// The magnetometer calibration in force (`None`: raw readings).
    pub calibration: Option<StoredCalibration>,
    /// The app's settings (layout, mode, theme, playback speed, …).
    pub settings: Settings,
}

/// A [`MagCalibration`] as stored in a session file (µT for recordings).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StoredCalibration {
    /// The fit: `"4"`, `"7"`, `"10"`, `"ellipsoid"` or `"joint"`.
    pub model: String,
    /// Hard-iron offset, µT.
    pub hard_iron_ut: [f64; 3],
    /// Soft-iron matrix, rows.
    pub soft_iron: [[f64; 3]; 3],
    /// `|m_cal|` of a perfect reading, µT.
    pub field_strength_ut: f64,
    /// The fitted field strength with a determinant-1 soft iron, µT.
    pub raw_field_strength_ut: f64,
    /// NXP fit error, percent.
    pub fit_error_percent: f64,
    /// Readings the fit used.
    pub samples_used: usize,
}

impl From<&MagCalibration> for StoredCalibration {
    fn from(c: &MagCalibration) -> Self {
        let s = &c.soft_iron;
        Self {
            model: c.model.as_str().to_owned(),
            hard_iron_ut: [c.hard_iron.x, c.hard_iron.y, c.hard_iron.z],
            soft_iron: [
                [s[(0, 0)], s[(0, 1)], s[(0, 2)]],
                [s[(1, 0)], s[(1, 1)], s[(1, 2)]],
                [s[(2, 0)], s[(2, 1)], s[(2, 2)]],
            ],
            field_strength_ut: c.field_strength,
            raw_field_strength_ut: c.raw_field_strength,
            fit_error_percent: c.fit_error_percent,
            samples_used: c.samples_used,
        }
    }
}

impl StoredCalibration {
    /// Back to a calibration.
    ///
    /// # Errors
    /// An unknown model name, a non-finite number, or a soft iron that is not invertible.
    pub fn to_calibration(&self) -> Result<MagCalibration, String> {
        let model = match self.model.as_str() {
            "4" => FitModel::Four,
            "7" => FitModel::Seven,
            "10" => FitModel::Ten,
            "ellipsoid" => FitModel::Ellipsoid,
            "joint" => FitModel::Joint,
            other => return Err(format!("unknown calibration model \"{other}\"")),
        };
        let hard_iron = Vector3::from(self.hard_iron_ut);
        let soft_iron = Matrix3::from_fn(|r, c| {
            self.soft_iron
                .get(r)
                .and_then(|row| row.get(c))
                .copied()
                .unwrap_or(f64::NAN)
        });
        let numbers_ok = hard_iron
            .iter()
            .chain(soft_iron.iter())
            .all(|v| v.is_finite())
            && self.field_strength_ut.is_finite()
            && self.raw_field_strength_ut.is_finite()
            && self.fit_error_percent.is_finite();
        if !numbers_ok {
            return Err("the calibration has a non-finite number".to_owned());
        }
        let det = soft_iron.determinant();
        if !(det.is_finite() && det.abs() > 1e-12) {
            return Err(format!(
                "the calibration's soft-iron matrix is singular (determinant {det:e})"
            ));
        }
        Ok(MagCalibration {
            model,
            hard_iron,
            soft_iron,
            field_strength: self.field_strength_ut,
            raw_field_strength: self.raw_field_strength_ut,
            fit_error_percent: self.fit_error_percent,
            samples_used: self.samples_used,
        })
    }
}

/// The session file's bytes: the x-io CSV of `samples` (its sidecar, [`Sidecar::session`],
/// carries `meta`).
pub fn saved_session_bytes(samples: &[ImuSample]) -> Vec<u8> {
    xio_csv_string(samples, &CsvWriteOptions::default()).into_bytes()
}

/// Read an older session file's session line (without its line end).
///
/// # Errors
/// Not a session line, malformed JSON, or a version newer than this build reads.
pub fn parse_saved_session_line(line: &[u8]) -> Result<SavedSessionMeta, String> {
    let text = std::str::from_utf8(line).map_err(|_| "the session line is not UTF-8")?;
    let json = text
        .trim_end_matches(['\r', '\n'])
        .strip_prefix(SAVED_SESSION_LINE_PREFIX)
        .ok_or("not a session line")?;
    let meta: SavedSessionMeta =
        serde_json::from_str(json).map_err(|e| format!("the session line is malformed: {e}"))?;
    if meta.imulab_session > SAVED_SESSION_VERSION {
        return Err(format!(
            "session file version {} is newer than this imulab reads ({SAVED_SESSION_VERSION})",
            meta.imulab_session
        ));
    }
    Ok(meta)
}

/// Watches the first bytes of a file as they stream past for an older session file's session
/// line (the loader feeds it every chunk; it stops looking after the first line).
#[derive(Debug, Default)]
pub struct SavedSessionSniffer {
    first_line: Vec<u8>,
    done: bool,
    result: Option<Box<Result<SavedSessionMeta, String>>>,
}

impl SavedSessionSniffer {
    /// Look at the next chunk of the file.
    pub fn feed(&mut self, chunk: &[u8]) {
        if self.done {
            return;
        }
        let end = chunk.iter().position(|&b| b == b'\n');
        let take = end.unwrap_or(chunk.len());
        let room = MAX_SAVED_SESSION_LINE_BYTES.saturating_sub(self.first_line.len());
        self.first_line
            .extend_from_slice(chunk.get(..take.min(room)).unwrap_or_default());
        let prefix = SAVED_SESSION_LINE_PREFIX.as_bytes();
        let n = self.first_line.len().min(prefix.len());
        if self.first_line.get(..n) != prefix.get(..n) {
            // Not a session file (a gzip file, a plain recording): stop looking.
            self.done = true;
            self.first_line = Vec::new();
            return;
        }
        if end.is_some() || self.first_line.len() >= MAX_SAVED_SESSION_LINE_BYTES {
            self.done = true;
            self.result = Some(Box::new(if end.is_some() {
                parse_saved_session_line(&self.first_line)
            } else {
                Err(format!(
                    "the session line is longer than {MAX_SAVED_SESSION_LINE_BYTES} bytes"
                ))
            }));
            self.first_line = Vec::new();
        }
    }

    /// The session found, if the file starts with a session line (`Err`: it did, but the line
    /// could not be read; the samples still load).
    pub fn finish(self) -> Option<Result<SavedSessionMeta, String>> {
        self.result.map(|r| *r)
    }
}

/// The version written in [`Sidecar::imulab_sidecar`]; sidecars of a newer version are refused
/// with a message (older versions are read).
pub const SIDECAR_VERSION: u32 = 1;

/// [`Sidecar::kind`] of a live recording of samples (the app's Record, `imulab record`).
pub const SIDECAR_KIND_RECORDING: &str = "live recording";
/// [`Sidecar::kind`] of a live recording of device orientations (`Time (s),W,X,Y,Z` rows).
pub const SIDECAR_KIND_ORIENTATIONS: &str = "device orientations";
/// [`Sidecar::kind`] of a saved session.
pub const SIDECAR_KIND_SESSION: &str = "session";

/// Largest sidecar read, bytes (settings and a calibration are a few kilobytes).
pub const MAX_SIDECAR_BYTES: usize = MAX_SAVED_SESSION_LINE_BYTES;

/// The sidecar of `csv_name`: the same name with `.json` added (`tumble.csv` →
/// `tumble.csv.json`), so it never clashes with a calibration saved as `tumble.json`.
pub fn sidecar_name(csv_name: &str) -> String {
    format!("{csv_name}.json")
}

/// `FILE.csv.json`, the JSON beside a CSV file imulab wrote (see the module docs). Every field
/// but the first two may be missing in a file (older or hand-written sidecars).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sidecar {
    /// Format version ([`SIDECAR_VERSION`]); its presence is what makes a JSON file a sidecar.
    pub imulab_sidecar: u32,
    /// What the CSV holds: [`SIDECAR_KIND_RECORDING`], [`SIDECAR_KIND_ORIENTATIONS`] or
    /// [`SIDECAR_KIND_SESSION`].
    pub kind: String,
    /// The CSV file's name when it was written.
    #[serde(default)]
    pub file: String,
    /// The imulab version that wrote it.
    #[serde(default)]
    pub written_by: String,
    /// Where the samples came from (the live source, e.g. `Serial /dev/ttyACM0 at 115200 baud`).
    #[serde(default)]
    pub source: Option<String>,
    /// The live protocol the samples arrived in (`MotionCal Raw:/Uni:`, `x-IMU3 ASCII`, …).
    #[serde(default)]
    pub format: Option<String>,
    /// The sample rate, Hz: measured from the arrival times for lines without timestamps
    /// (`Raw:` lines), which the time column then follows.
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Samples (or device orientations) in the CSV.
    #[serde(default)]
    pub samples: usize,
    /// What the CSV's magnetometer columns are: always `"raw"` (the calibration below is not
    /// applied to them).
    #[serde(default)]
    pub magnetometer_columns: String,
    /// The magnetometer calibration in force when the file was written (`None`: raw readings);
    /// `m_cal = soft_iron · (m_raw − hard_iron)`, µT. Opening the CSV re-applies it.
    #[serde(default)]
    pub calibration: Option<StoredCalibration>,
    /// A saved session's position and settings (kind [`SIDECAR_KIND_SESSION`]).
    #[serde(default)]
    pub session: Option<SavedSessionMeta>,
}

impl Sidecar {
    /// A sidecar of `kind` for the CSV `file` (no source, calibration or session yet).
    pub fn new(kind: &str, file: &str) -> Self {
        Self {
            imulab_sidecar: SIDECAR_VERSION,
            kind: kind.to_owned(),
            file: file.to_owned(),
            written_by: concat!("imulab ", env!("CARGO_PKG_VERSION")).to_owned(),
            source: None,
            format: None,
            rate_hz: None,
            samples: 0,
            magnetometer_columns: "raw".to_owned(),
            calibration: None,
            session: None,
        }
    }

    /// A saved session's sidecar.
    pub fn for_session(file: &str, samples: usize, meta: SavedSessionMeta) -> Self {
        let mut sidecar = Self::new(SIDECAR_KIND_SESSION, file);
        sidecar.samples = samples;
        sidecar.source = Some(meta.recording_name.clone());
        sidecar.calibration.clone_from(&meta.calibration);
        sidecar.session = Some(meta);
        sidecar
    }

    /// The sidecar as pretty-printed JSON (with a final line end).
    pub fn to_json(&self) -> String {
        // Plain data: serde_json cannot fail on it; say so in the file if it ever did.
        let mut json = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"error\": \"cannot write the sidecar: {e}\"}}"));
        json.push('\n');
        json
    }

    /// Read a sidecar.
    ///
    /// # Errors
    /// Not JSON, not a sidecar (no `imulab_sidecar`), too large, or a version newer than this
    /// build reads.
    pub fn from_json(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() > MAX_SIDECAR_BYTES {
            return Err(format!(
                "the sidecar is larger than {MAX_SIDECAR_BYTES} bytes"
            ));
        }
        // Through `from_str`, as the session line is read: with one reader type serde builds
        // one copy of the calibration's deserialiser (in the .wasm too), not one per reader.
        let text = std::str::from_utf8(bytes).map_err(|_| "not an imulab sidecar: not UTF-8")?;
        let sidecar: Self =
            serde_json::from_str(text).map_err(|e| format!("not an imulab sidecar: {e}"))?;
        if sidecar.imulab_sidecar > SIDECAR_VERSION {
            return Err(format!(
                "sidecar version {} is newer than this imulab reads ({SIDECAR_VERSION})",
                sidecar.imulab_sidecar
            ));
        }
        if let Some(session) = &sidecar.session
            && session.imulab_session > SAVED_SESSION_VERSION
        {
            return Err(format!(
                "session version {} is newer than this imulab reads ({SAVED_SESSION_VERSION})",
                session.imulab_session
            ));
        }
        Ok(sidecar)
    }

    /// Whether a file named `name` with these first bytes is meant as a sidecar: a `.json` name
    /// and a JSON object.
    pub fn looks_like(name: &str, bytes: &[u8]) -> bool {
        name.to_ascii_lowercase().ends_with(".json")
            && bytes
                .iter()
                .find(|b| !b.is_ascii_whitespace())
                .is_some_and(|b| *b == b'{')
    }
}

/// A CSV file and its sidecar, saved together (the sidecar as [`sidecar_name`] of the name the
/// CSV is saved under).
#[derive(Clone, Debug, PartialEq)]
pub struct CsvWithSidecar {
    /// Suggested file name of the CSV.
    pub file_name: String,
    /// The CSV's bytes.
    pub csv: Vec<u8>,
    /// The sidecar ([`Sidecar::file`] is set to the name the CSV is saved under).
    pub sidecar: Sidecar,
}

impl CsvWithSidecar {
    /// The sidecar's JSON for the CSV saved as `saved_as` (a file name).
    pub fn sidecar_json(&self, saved_as: &str) -> String {
        let mut sidecar = self.sidecar.clone();
        saved_as.clone_into(&mut sidecar.file);
        sidecar.to_json()
    }
}
