//! A calibration written in each convention users meet, each with its equation, and read back.
//!
//! imulab's model is `m_cal = soft_iron · (m_raw − hard_iron)` (column vectors). Each format
//! states its own form of it:
//!
//! | format | file | equation |
//! |---|---|---|
//! | [`ExportFormat::Json`] | `imulab_mag_cal.json` | `m_cal = soft_iron · (m_raw − hard_iron)` |
//! | [`ExportFormat::CHeader`] | `imulab_mag_cal.h` | the same, as `static const float` arrays |
//! | [`ExportFormat::MotionCal`] | `imulab_mag_cal.bin` | the 68-byte packet of [`super::packet`] |
//! | [`ExportFormat::Fusion`] | `imulab_mag_cal_fusion.h` | x-io Fusion `FusionCalibrationMagnetic`: `m_c = S·(m − h)` |
//! | [`ExportFormat::Matlab`] | `imulab_mag_cal.m` | MATLAB `magcal`: `C = (D − b)·A`, row vectors, so `A = soft_ironᵀ` |
//! | [`ExportFormat::Magneto`] | `imulab_mag_cal_magneto.txt` | Magneto: `Hcalc = Ainv·(H − B)` |
//!
//! x-io Fusion: `FusionCalibration.h` (github.com/xioTechnologies/Fusion) defines
//! `FusionCalibrationMagnetic(uncalibrated, softIronMatrix, hardIronOffset)` as
//! `softIronMatrix · (uncalibrated − hardIronOffset)`, `FusionMatrix` initialised row by row.
//! MATLAB's `magcal` returns `A` (3×3), `b` (1×3) and `expmfs` with `C = (D − b)·A` for
//! N×3 data `D`. Magneto (sailboatinstruments.blogspot.com) prints `Combined bias vector B` and
//! `Correction matrix Ainv, using Hm=…` with `Hcalc = Ainv*(H-B)`; [`import`] reads Magneto's own
//! output as well as imulab's.
//!
//! Text formats print every number as the shortest decimal that reads back to the same `f64`
//! (`f32` for the C formats, which store `float`), except Magneto's layout (4 decimals for `B`,
//! 6 for `Ainv`). [`import`] never panics, whatever the bytes.
//!
//! The writers are in `write_*.rs` (C header and Fusion together in `write_c.rs`), the readers in
//! `import_*.rs` (the four text formats together in `import_text.rs`); JSON goes through
//! `serde_json` both ways.

mod import_json;
mod import_motioncal;
mod import_text;
mod write_c;
mod write_json;
mod write_magneto;
mod write_matlab;
mod write_motioncal;

pub use write_motioncal::motioncal_packet;

use super::auto::CalibrationReport;
use super::packet::{PacketError, encode_motioncal_packet};
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// The model in words, as every export states it.
pub const MODEL_EQUATION: &str = "m_cal = soft_iron · (m_raw − hard_iron)";

/// An export format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExportFormat {
    /// The `imulab calibrate --json` object.
    Json,
    /// A C header with `static const float` arrays.
    CHeader,
    /// `MotionCal`'s 68-byte binary calibration packet (`Adafruit_Sensor_Calibration`, PJRC).
    MotionCal,
    /// x-io Fusion's `FusionMatrix` / `FusionVector` initialisers.
    Fusion,
    /// A MATLAB script defining `magcal`'s `A`, `b` and `expmfs`.
    Matlab,
    /// Magneto's `B` and `Ainv` layout.
    Magneto,
}

impl ExportFormat {
    /// Every format, in menu order.
    pub const ALL: [Self; 6] = [
        Self::Json,
        Self::CHeader,
        Self::MotionCal,
        Self::Fusion,
        Self::Matlab,
        Self::Magneto,
    ];

    /// The CLI name: `json`, `c-header`, `motioncal`, `fusion`, `matlab`, `magneto`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::CHeader => "c-header",
            Self::MotionCal => "motioncal",
            Self::Fusion => "fusion",
            Self::Matlab => "matlab",
            Self::Magneto => "magneto",
        }
    }

    /// The format with this CLI name (ASCII case-insensitive), if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(name.trim()))
    }

    /// A human-readable label for menus.
    pub fn label(self) -> &'static str {
        match self {
            Self::Json => "JSON",
            Self::CHeader => "C header",
            Self::MotionCal => "MotionCal packet (68 bytes)",
            Self::Fusion => "x-io Fusion",
            Self::Matlab => "MATLAB magcal",
            Self::Magneto => "Magneto",
        }
    }

    /// Suggested file name for a download.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Json => "imulab_mag_cal.json",
            Self::CHeader => "imulab_mag_cal.h",
            Self::MotionCal => "imulab_mag_cal.bin",
            Self::Fusion => "imulab_mag_cal_fusion.h",
            Self::Matlab => "imulab_mag_cal.m",
            Self::Magneto => "imulab_mag_cal_magneto.txt",
        }
    }

    /// MIME type for a download: `application/json`, `text/x-c` (C header, Fusion),
    /// `application/octet-stream` (`MotionCal`), `text/x-matlab`, `text/plain` (Magneto).
    pub fn mime_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::CHeader | Self::Fusion => "text/x-c",
            Self::MotionCal => "application/octet-stream",
            Self::Matlab => "text/x-matlab",
            Self::Magneto => "text/plain",
        }
    }

    /// Whether the export is binary (only [`Self::MotionCal`]); the others are UTF-8 text.
    pub fn is_binary(self) -> bool {
        self == Self::MotionCal
    }

    /// The format's own form of the model, one line.
    pub fn equation(self) -> &'static str {
        match self {
            Self::Json | Self::CHeader => MODEL_EQUATION,
            Self::MotionCal => {
                "m_cal = soft_iron · (m_raw − hard_iron) (Adafruit_Sensor_Calibration::calibrate)"
            }
            Self::Fusion => "m_c = S·(m − h)",
            Self::Matlab => "C = (D − b)·A (row vectors; A = soft_iron transposed)",
            Self::Magneto => "Hcalc = Ainv·(H − B)",
        }
    }

    /// [`Self::equation`] in ASCII, for C and MATLAB comments.
    fn ascii_equation(self) -> &'static str {
        match self {
            Self::Json | Self::CHeader | Self::MotionCal => {
                "m_cal = soft_iron * (m_raw - hard_iron)"
            }
            Self::Fusion => "m_c = S * (m - h)",
            Self::Matlab => "C = (D - b) * A   (D, C: N-by-3, one reading per row; A = soft_iron')",
            Self::Magneto => "Hcalc = Ainv*(H-B)",
        }
    }
}

impl std::fmt::Display for ExportFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Values an export can carry besides the magnetometer calibration (only the `MotionCal`
/// packet has room for them; the other formats ignore them).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExportExtras {
    /// Accelerometer zero-g offsets, m/s² (Adafruit's `accel_zerog`). Default zero.
    pub accel_offset_m_s2: Vector3<f64>,
    /// Gyroscope zero-rate offsets, rad/s (Adafruit's `gyro_zerorate`). Default zero.
    pub gyro_offset_rad_s: Vector3<f64>,
}

/// A calibration read back from an export, in imulab's convention
/// `m_cal = soft_iron · (m_raw − hard_iron)` whatever the format's own.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedCalibration {
    /// Hard-iron offset (the units of the export).
    pub hard_iron: Vector3<f64>,
    /// Soft-iron matrix (dimensionless), already converted to imulab's convention.
    pub soft_iron: Matrix3<f64>,
    /// Field strength `|m_cal|`, where the format carries it.
    pub field_strength: Option<f64>,
    /// Model name (`"10"`, `"joint"` …), where the format carries it (JSON only).
    pub model: Option<String>,
    /// Units label (`"uT"` or `"counts"`), where the format carries it.
    pub units: Option<String>,
}

impl ImportedCalibration {
    /// `soft_iron · (m_raw − hard_iron)`.
    pub fn apply(&self, m_raw: &Vector3<f64>) -> Vector3<f64> {
        self.soft_iron * (m_raw - self.hard_iron)
    }
}

/// Why bytes could not be imported.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ExportError {
    /// The text does not have the format's layout.
    #[error("not a valid {format} calibration: {reason}")]
    Malformed {
        /// The format's CLI name.
        format: &'static str,
        /// What is missing or wrong.
        reason: String,
    },
    /// A value the format's numbers cannot carry: NaN, infinite, or beyond `f32`'s range
    /// (`|x| > f32::MAX`) in the `MotionCal` packet, which would hold ±inf.
    #[error("{field} is {value:e}, which the {format} export's numbers cannot carry")]
    NotRepresentable {
        /// The format's CLI name.
        format: &'static str,
        /// The field, as `imulab calibrate --json` names it (`hard_iron[0]`, `soft_iron[1][2]` …).
        field: String,
        /// Its value.
        value: f64,
    },
    /// The `MotionCal` packet is invalid.
    #[error("{source}")]
    Packet {
        /// The packet error.
        #[from]
        source: PacketError,
    },
}

/// Units label of a report: `"uT"` when the readings were µT (the report then carries a field
/// plausibility check), `"counts"` otherwise.
pub fn units_label(report: &CalibrationReport) -> &'static str {
    if report.field_check.is_some() {
        "uT"
    } else {
        "counts"
    }
}

/// Exports `report` in `format` with no extras (zero accelerometer and gyroscope offsets).
///
/// # Errors
/// [`ExportError::NotRepresentable`] for the `MotionCal` packet of a calibration with a value
/// its `f32` cannot carry (the text formats write every finite `f64`).
pub fn export(report: &CalibrationReport, format: ExportFormat) -> Result<Vec<u8>, ExportError> {
    export_with(report, format, &ExportExtras::default())
}

/// Exports `report` in `format`; `extras` fill the `MotionCal` packet's offsets.
///
/// # Errors
/// As [`export`].
pub fn export_with(
    report: &CalibrationReport,
    format: ExportFormat,
    extras: &ExportExtras,
) -> Result<Vec<u8>, ExportError> {
    Ok(match format {
        ExportFormat::Json => write_json::json(report),
        ExportFormat::CHeader => write_c::c_header(report).into_bytes(),
        ExportFormat::MotionCal => {
            encode_motioncal_packet(&motioncal_packet(report, extras)?).to_vec()
        }
        ExportFormat::Fusion => write_c::fusion(report).into_bytes(),
        ExportFormat::Matlab => write_matlab::matlab(report).into_bytes(),
        ExportFormat::Magneto => write_magneto::magneto(report).into_bytes(),
    })
}

/// Reads an export back (also Magneto's own output, and any `MotionCal` packet). Never panics.
///
/// # Errors
/// [`ExportError::Malformed`] when the bytes do not have the format's layout (or, for the text
/// formats, are not UTF-8, or hold a number that is not finite); [`ExportError::Packet`] for an
/// invalid `MotionCal` packet.
pub fn import(format: ExportFormat, bytes: &[u8]) -> Result<ImportedCalibration, ExportError> {
    let text = || std::str::from_utf8(bytes).map_err(|_| malformed(format, "not UTF-8 text"));
    match format {
        ExportFormat::MotionCal => import_motioncal::motioncal(bytes),
        ExportFormat::Json => import_json::json(text()?),
        ExportFormat::CHeader => import_text::c_header(text()?),
        ExportFormat::Fusion => import_text::fusion(text()?),
        ExportFormat::Matlab => import_text::matlab(text()?),
        ExportFormat::Magneto => import_text::magneto(text()?),
    }
}

/// [`ExportError::Malformed`] for `format`.
fn malformed(format: ExportFormat, reason: impl Into<String>) -> ExportError {
    ExportError::Malformed {
        format: format.name(),
        reason: reason.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for f in ExportFormat::ALL {
            assert_eq!(ExportFormat::from_name(f.name()), Some(f));
            assert!(!f.equation().contains('\n'));
            assert!(f.file_name().starts_with("imulab_mag_cal"));
            assert_eq!(f.is_binary(), f.mime_type() == "application/octet-stream");
        }
        assert_eq!(
            ExportFormat::from_name("C-Header"),
            Some(ExportFormat::CHeader)
        );
        assert_eq!(ExportFormat::from_name("csv"), None);
    }
}
