//! Saved sessions (the file "Save session" writes): a recording saved with the calibration in
//! force, the playback position and the settings, reopened as it was.
//!
//! The file is the x-io CSV layout of the samples (so any tool that reads imulab recordings
//! reads it) preceded by one comment line, [`SAVED_SESSION_LINE_PREFIX`] followed by the saved
//! session's JSON on one line ([`SavedSessionMeta`]). Core's parser skips `# imulab …` lines, so
//! the samples load through the same path as any recording; the app's loader picks the JSON up on
//! the way (see [`SavedSessionSniffer`]) and applies it once the recording is in. The
//! magnetometer columns stay raw; the calibration is in the JSON
//! (`m_cal = soft_iron · (m_raw − hard_iron)`, µT).

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use imulab_core::calibration::{FitModel, MagCalibration};
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use nalgebra::{Matrix3, Vector3};

use crate::settings::Settings;

/// The first line of a session file starts with this, then the JSON.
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

/// The session file's bytes: the session line, then the x-io CSV of `samples`.
pub fn saved_session_bytes(samples: &[ImuSample], meta: &SavedSessionMeta) -> Vec<u8> {
    // serde_json writes a struct without line breaks (strings escape theirs), so the JSON is
    // one line; it cannot fail for these plain types, but say so in the file if it ever did.
    let json = serde_json::to_string(meta)
        .unwrap_or_else(|e| format!("{{\"error\":\"cannot write the session: {e}\"}}"));
    let mut out = String::with_capacity(json.len() + 64 + samples.len() * 120);
    out.push_str(SAVED_SESSION_LINE_PREFIX);
    out.push_str(&json);
    out.push('\n');
    out.push_str(&xio_csv_string(samples, &CsvWriteOptions::default()));
    out.into_bytes()
}

/// Read a session line (without its line end).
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

/// Watches the first bytes of a file as they stream past for a session line (the loader feeds
/// it every chunk; it stops looking after the first line).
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
