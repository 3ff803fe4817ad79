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

use super::auto::CalibrationReport;
use super::packet::{
    MotionCalPacket, PacketError, decode_motioncal_packet, encode_motioncal_packet,
};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write as _;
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
            Self::Matlab => "C = (D − b)·A (row vectors; A = soft_ironᵀ)",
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
        ExportFormat::Json => json(report).into_bytes(),
        ExportFormat::CHeader => c_header(report).into_bytes(),
        ExportFormat::MotionCal => {
            encode_motioncal_packet(&motioncal_packet(report, extras)?).to_vec()
        }
        ExportFormat::Fusion => fusion(report).into_bytes(),
        ExportFormat::Matlab => matlab(report).into_bytes(),
        ExportFormat::Magneto => magneto(report).into_bytes(),
    })
}

/// The `MotionCal` packet of a report (floats rounded to `f32`).
///
/// # Errors
/// [`ExportError::NotRepresentable`] naming the first value (offsets, hard iron, field
/// strength, soft iron, in the packet's order) that is NaN, infinite or beyond `±f32::MAX`:
/// the packet would carry it as NaN or ±inf, which firmware takes as a calibration.
pub fn motioncal_packet(
    report: &CalibrationReport,
    extras: &ExportExtras,
) -> Result<MotionCalPacket, ExportError> {
    let c = &report.calibration;
    let max = f64::from(f32::MAX);
    let check = |field: &dyn Fn() -> String, value: f64| {
        if value.is_finite() && value.abs() <= max {
            Ok(())
        } else {
            Err(ExportError::NotRepresentable {
                format: ExportFormat::MotionCal.name(),
                field: field(),
                value,
            })
        }
    };
    for (name, v) in [
        ("accel_offset", &extras.accel_offset_m_s2),
        ("gyro_offset", &extras.gyro_offset_rad_s),
        ("hard_iron", &c.hard_iron),
    ] {
        for (i, x) in v.iter().enumerate() {
            check(&|| format!("{name}[{i}]"), *x)?;
        }
    }
    check(&|| "field_strength".to_owned(), c.field_strength)?;
    for i in 0..3 {
        for j in 0..3 {
            check(&|| format!("soft_iron[{i}][{j}]"), c.soft_iron[(i, j)])?;
        }
    }
    // f64 → f32 is the packet's precision (the values were checked to be within f32's range).
    let v = |v: &Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    Ok(MotionCalPacket {
        accel_offset_m_s2: v(&extras.accel_offset_m_s2),
        gyro_offset_rad_s: v(&extras.gyro_offset_rad_s),
        mag_hard_iron_ut: v(&c.hard_iron),
        field_strength_ut: c.field_strength as f32,
        soft_iron: std::array::from_fn(|i| std::array::from_fn(|j| c.soft_iron[(i, j)] as f32)),
    })
}

/// Shortest round-trip decimal of an `f64`, or `null` if not finite (JSON).
fn jnum(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".to_owned()
    }
}

/// Shortest round-trip decimal of an `f64` for MATLAB (`NaN` if not finite).
fn mnum(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "NaN".to_owned()
    }
}

/// A C `float` literal: shortest round-trip decimal of the `f32`, always with `.` or an exponent.
fn cnum(x: f64) -> String {
    // The C arrays are `float`.
    let f = x as f32;
    if f.is_finite() {
        format!("{f:?}f")
    } else {
        "0.0f /* not finite */".to_owned()
    }
}

fn jstr(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if u32::from(c) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn jvec(v: &Vector3<f64>) -> String {
    format!("[{},{},{}]", jnum(v.x), jnum(v.y), jnum(v.z))
}

fn jmat(m: &Matrix3<f64>) -> String {
    let rows: Vec<String> = (0..3)
        .map(|i| {
            format!(
                "[{},{},{}]",
                jnum(m[(i, 0)]),
                jnum(m[(i, 1)]),
                jnum(m[(i, 2)])
            )
        })
        .collect();
    format!("[{}]", rows.join(","))
}

/// The `imulab calibrate --json` object (with `equation` and `reason`), one line.
fn json(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let incl = report
        .inclination
        .as_ref()
        .map_or_else(|| "null".to_owned(), |i| jnum(i.mean_rad.to_degrees()));
    let unc = report.uncertainty.as_ref().map_or_else(
        || "null".to_owned(),
        |u| {
            format!(
                "{{\"hard_iron_sigma\":{},\"field_strength_sigma\":{}}}",
                jvec(&u.hard_iron_sigma),
                jnum(u.field_strength_sigma)
            )
        },
    );
    let warnings: Vec<String> = report.warnings.iter().map(|w| jstr(w)).collect();
    format!(
        "{{\"model\":{},\"equation\":{},\"hard_iron\":{},\"soft_iron\":{},\"field_strength\":{},\
         \"units\":{},\"fit_error_percent\":{},\"inclination_deg\":{incl},\"samples_used\":{},\
         \"coverage\":{{\"gaps_percent\":{},\"variance_percent\":{},\"wobble_percent\":{}}},\
         \"uncertainty\":{unc},\"reason\":{},\"warnings\":[{}]}}",
        jstr(c.model.as_str()),
        jstr(MODEL_EQUATION),
        jvec(&c.hard_iron),
        jmat(&c.soft_iron),
        jnum(c.field_strength),
        jstr(units_label(report)),
        jnum(c.fit_error_percent),
        c.samples_used,
        jnum(report.coverage.gaps_percent),
        jnum(report.coverage.variance_percent),
        jnum(report.coverage.wobble_percent),
        jstr(&report.reason),
        warnings.join(",")
    )
}

fn c_header(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* imulab magnetometer calibration (model {}).",
        c.model.as_str()
    );
    let _ = writeln!(s, " *");
    let _ = writeln!(s, " *   {}", ExportFormat::CHeader.ascii_equation());
    let _ = writeln!(
        s,
        " *   m_cal[i] = sum_j imulab_mag_soft_iron[i][j] * (m_raw[j] - imulab_mag_hard_iron[j])"
    );
    let _ = writeln!(s, " *");
    let _ = writeln!(
        s,
        " * hard iron and field strength in {units}; soft iron dimensionless (row-major)."
    );
    let _ = writeln!(
        s,
        " * NXP fit error {:.3} %, {} readings used.",
        c.fit_error_percent, c.samples_used
    );
    let _ = writeln!(s, " */");
    let _ = writeln!(s, "#ifndef IMULAB_MAG_CAL_H\n#define IMULAB_MAG_CAL_H\n");
    let _ = writeln!(s, "/* Hard-iron offset, {units}. */");
    let _ = writeln!(
        s,
        "static const float imulab_mag_hard_iron[3] = {{ {}, {}, {} }};\n",
        cnum(c.hard_iron.x),
        cnum(c.hard_iron.y),
        cnum(c.hard_iron.z)
    );
    let _ = writeln!(s, "/* Soft-iron matrix, row-major, dimensionless. */");
    let _ = writeln!(s, "static const float imulab_mag_soft_iron[3][3] = {{");
    for i in 0..3 {
        let _ = writeln!(
            s,
            "    {{ {}, {}, {} }},",
            cnum(c.soft_iron[(i, 0)]),
            cnum(c.soft_iron[(i, 1)]),
            cnum(c.soft_iron[(i, 2)])
        );
    }
    let _ = writeln!(s, "}};\n");
    let _ = writeln!(s, "/* Field strength |m_cal|, {units}. */");
    let _ = writeln!(
        s,
        "static const float imulab_mag_field_strength = {};\n",
        cnum(c.field_strength)
    );
    let _ = writeln!(s, "#endif /* IMULAB_MAG_CAL_H */");
    s
}

fn fusion(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    let m = &c.soft_iron;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* imulab magnetometer calibration for x-io Fusion (model {}).",
        c.model.as_str()
    );
    let _ = writeln!(s, " *   {}", ExportFormat::Fusion.ascii_equation());
    let _ = writeln!(
        s,
        " *   magnetometer = FusionCalibrationMagnetic(magnetometer, softIronMatrix, hardIronOffset);"
    );
    let _ = writeln!(
        s,
        " * hardIronOffset in {units}; softIronMatrix row by row, dimensionless."
    );
    let _ = writeln!(s, " * field strength: {} {units}", cnum(c.field_strength));
    let _ = writeln!(s, " */");
    let _ = writeln!(
        s,
        "const FusionMatrix softIronMatrix = {{{}, {}, {}, {}, {}, {}, {}, {}, {}}};",
        cnum(m[(0, 0)]),
        cnum(m[(0, 1)]),
        cnum(m[(0, 2)]),
        cnum(m[(1, 0)]),
        cnum(m[(1, 1)]),
        cnum(m[(1, 2)]),
        cnum(m[(2, 0)]),
        cnum(m[(2, 1)]),
        cnum(m[(2, 2)])
    );
    let _ = writeln!(
        s,
        "const FusionVector hardIronOffset = {{{}, {}, {}}};",
        cnum(c.hard_iron.x),
        cnum(c.hard_iron.y),
        cnum(c.hard_iron.z)
    );
    s
}

fn matlab(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    // C = (D − b)·A with row vectors: C_row = (m − h)ᵀ·A, so A = soft_ironᵀ.
    let a = c.soft_iron.transpose();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "% imulab magnetometer calibration in MATLAB magcal's convention (model {}):",
        c.model.as_str()
    );
    let _ = writeln!(s, "%   {}", ExportFormat::Matlab.ascii_equation());
    let _ = writeln!(s, "% b and expmfs in {units}; A dimensionless.");
    let _ = writeln!(
        s,
        "A = [{} {} {}; {} {} {}; {} {} {}];",
        mnum(a[(0, 0)]),
        mnum(a[(0, 1)]),
        mnum(a[(0, 2)]),
        mnum(a[(1, 0)]),
        mnum(a[(1, 1)]),
        mnum(a[(1, 2)]),
        mnum(a[(2, 0)]),
        mnum(a[(2, 1)]),
        mnum(a[(2, 2)])
    );
    let _ = writeln!(
        s,
        "b = [{} {} {}];",
        mnum(c.hard_iron.x),
        mnum(c.hard_iron.y),
        mnum(c.hard_iron.z)
    );
    let _ = writeln!(s, "expmfs = {};", mnum(c.field_strength));
    let _ = writeln!(s, "% calibrated = (raw - b) * A;");
    s
}

fn magneto(report: &CalibrationReport) -> String {
    let c = &report.calibration;
    let units = units_label(report);
    let h = &c.hard_iron;
    let m = &c.soft_iron;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "imulab magnetometer calibration in Magneto's layout (model {}, units {units})\n",
        c.model.as_str()
    );
    let _ = writeln!(s, "Combined bias vector B:");
    let _ = writeln!(s, " {:10.4} {:10.4} {:10.4}\n", h.x, h.y, h.z);
    let _ = writeln!(
        s,
        "Correction matrix Ainv, using Hm= {:10.4}:",
        c.field_strength
    );
    for i in 0..3 {
        let _ = writeln!(
            s,
            " {:11.6} {:11.6} {:11.6}",
            m[(i, 0)],
            m[(i, 1)],
            m[(i, 2)]
        );
    }
    let _ = writeln!(s, "\nWhere {}", ExportFormat::Magneto.ascii_equation());
    s
}

/// Reads an export back (also Magneto's own output, and any `MotionCal` packet). Never panics.
pub fn import(format: ExportFormat, bytes: &[u8]) -> Result<ImportedCalibration, ExportError> {
    if format == ExportFormat::MotionCal {
        let p = decode_motioncal_packet(bytes)?;
        // A packet may carry any bits (an f64 calibration beyond f32's range is written as
        // infinity): refused here as the text formats refuse non-finite numbers.
        let values = p.cal1_values().into_iter().chain(p.cal2_values());
        if let Some(bad) = values.into_iter().find(|x| !x.is_finite()) {
            return Err(ExportError::Malformed {
                format: format.name(),
                reason: format!("the packet holds a non-finite value ({bad})"),
            });
        }
        let v = |a: [f32; 3]| Vector3::new(f64::from(a[0]), f64::from(a[1]), f64::from(a[2]));
        return Ok(ImportedCalibration {
            hard_iron: v(p.mag_hard_iron_ut),
            soft_iron: Matrix3::from_fn(|i, j| f64::from(p.soft_iron[i][j])),
            field_strength: Some(f64::from(p.field_strength_ut)),
            model: None,
            units: None,
        });
    }
    let name = format.name();
    let malformed = |reason: &str| ExportError::Malformed {
        format: name,
        reason: reason.to_owned(),
    };
    let text = std::str::from_utf8(bytes).map_err(|_| malformed("not UTF-8 text"))?;
    match format {
        ExportFormat::Json => import_json(text),
        ExportFormat::CHeader => {
            let hard = numbers_after(text, "imulab_mag_hard_iron[3] =", 3)
                .ok_or_else(|| malformed("no imulab_mag_hard_iron[3] with 3 numbers"))?;
            let soft = numbers_after(text, "imulab_mag_soft_iron[3][3] =", 9)
                .ok_or_else(|| malformed("no imulab_mag_soft_iron[3][3] with 9 numbers"))?;
            let field = numbers_after(text, "imulab_mag_field_strength =", 1);
            Ok(ImportedCalibration {
                hard_iron: Vector3::new(hard[0], hard[1], hard[2]),
                soft_iron: Matrix3::from_row_slice(&soft),
                field_strength: field.map(|f| f[0]),
                model: None,
                units: None,
            })
        }
        ExportFormat::Fusion => {
            let soft = numbers_after(text, "softIronMatrix =", 9)
                .ok_or_else(|| malformed("no softIronMatrix = {9 numbers}"))?;
            let hard = numbers_after(text, "hardIronOffset =", 3)
                .ok_or_else(|| malformed("no hardIronOffset = {3 numbers}"))?;
            Ok(ImportedCalibration {
                hard_iron: Vector3::new(hard[0], hard[1], hard[2]),
                soft_iron: Matrix3::from_row_slice(&soft),
                field_strength: numbers_after(text, "field strength:", 1).map(|f| f[0]),
                model: None,
                units: None,
            })
        }
        ExportFormat::Matlab => {
            let a = numbers_after(text, "A =", 9).ok_or_else(|| malformed("no A = [9 numbers]"))?;
            let b = numbers_after(text, "b =", 3).ok_or_else(|| malformed("no b = [3 numbers]"))?;
            // A = soft_ironᵀ (row-vector convention).
            Ok(ImportedCalibration {
                hard_iron: Vector3::new(b[0], b[1], b[2]),
                soft_iron: Matrix3::from_row_slice(&a).transpose(),
                field_strength: numbers_after(text, "expmfs =", 1).map(|f| f[0]),
                model: None,
                units: None,
            })
        }
        ExportFormat::Magneto => {
            let b = numbers_after(text, "Combined bias vector B:", 3)
                .ok_or_else(|| malformed("no 'Combined bias vector B:' with 3 numbers"))?;
            let start = text
                .find("Correction matrix Ainv")
                .ok_or_else(|| malformed("no 'Correction matrix Ainv'"))?;
            let rest = &text[start..];
            let field = rest
                .find("Hm=")
                .and_then(|k| numbers_after(&rest[k..], "Hm=", 1))
                .map(|f| f[0]);
            let colon = rest
                .find(':')
                .ok_or_else(|| malformed("no ':' after 'Correction matrix Ainv'"))?;
            let a = numbers_after(&rest[colon..], ":", 9)
                .ok_or_else(|| malformed("Ainv needs 9 numbers"))?;
            Ok(ImportedCalibration {
                hard_iron: Vector3::new(b[0], b[1], b[2]),
                soft_iron: Matrix3::from_row_slice(&a),
                field_strength: field,
                model: None,
                units: None,
            })
        }
        ExportFormat::MotionCal => Err(malformed("unreachable")),
    }
}

/// The first `count` numbers after an occurrence of `key` in `text`, separated by spaces,
/// commas, braces, brackets, semicolons or colons (C `f` suffixes allowed). `None` unless some
/// occurrence of `key` is followed by `count` finite numbers before any other character.
fn numbers_after(text: &str, key: &str, count: usize) -> Option<Vec<f64>> {
    // The first occurrence of `key` followed by `count` numbers (earlier ones may be comments).
    text.match_indices(key)
        .find_map(|(k, _)| numbers_at(&text[k + key.len()..], count))
}

fn numbers_at(rest: &str, count: usize) -> Option<Vec<f64>> {
    let mut out = Vec::with_capacity(count);
    let bytes = rest.as_bytes();
    let mut i = 0;
    while out.len() < count && i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' {
            let mut j = i;
            while j < bytes.len()
                && (bytes[j].is_ascii_digit()
                    || matches!(bytes[j], b'-' | b'+' | b'.' | b'e' | b'E'))
            {
                j += 1;
            }
            let v: f64 = rest.get(i..j)?.parse().ok()?;
            if !v.is_finite() {
                return None;
            }
            out.push(v);
            // A C `f` suffix.
            if j < bytes.len() && (bytes[j] == b'f' || bytes[j] == b'F') {
                j += 1;
            }
            i = j;
        } else if c.is_ascii_whitespace()
            || matches!(c, b',' | b'{' | b'}' | b'[' | b']' | b';' | b':')
        {
            i += 1;
        } else {
            return None;
        }
    }
    (out.len() == count).then_some(out)
}

// ---- A small JSON reader (the core has no JSON dependency; it ships to wasm). ----

#[derive(Clone, Debug, PartialEq)]
enum Json {
    Null,
    Bool(bool),
    Number(f64),
    String(String),
    Array(Vec<Json>),
    Object(Vec<(String, Json)>),
}

impl Json {
    fn get(&self, key: &str) -> Option<&Json> {
        match self {
            Json::Object(members) => members.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        }
    }
    fn as_f64(&self) -> Option<f64> {
        match self {
            Json::Number(x) => Some(*x),
            _ => None,
        }
    }
    fn as_str(&self) -> Option<&str> {
        match self {
            Json::String(s) => Some(s),
            _ => None,
        }
    }
    fn numbers(&self) -> Option<Vec<f64>> {
        match self {
            Json::Array(items) => items.iter().map(Json::as_f64).collect(),
            _ => None,
        }
    }
}

struct JsonReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

const JSON_MAX_DEPTH: usize = 64;

impl JsonReader<'_> {
    fn ws(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }
    fn eat(&mut self, c: u8) -> Result<(), String> {
        self.ws();
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(format!("expected '{}' at byte {}", c as char, self.pos))
        }
    }
    fn literal(&mut self, word: &str, value: Json) -> Result<Json, String> {
        if self.bytes.get(self.pos..self.pos + word.len()) == Some(word.as_bytes()) {
            self.pos += word.len();
            Ok(value)
        } else {
            Err(format!("unexpected token at byte {}", self.pos))
        }
    }
    fn value(&mut self, depth: usize) -> Result<Json, String> {
        if depth > JSON_MAX_DEPTH {
            return Err("nested too deeply".to_owned());
        }
        self.ws();
        match self.peek() {
            None => Err("unexpected end".to_owned()),
            Some(b'{') => {
                self.pos += 1;
                let mut members = Vec::new();
                self.ws();
                if self.peek() == Some(b'}') {
                    self.pos += 1;
                    return Ok(Json::Object(members));
                }
                loop {
                    self.ws();
                    let key = self.string()?;
                    self.eat(b':')?;
                    let v = self.value(depth + 1)?;
                    members.push((key, v));
                    self.ws();
                    match self.peek() {
                        Some(b',') => self.pos += 1,
                        Some(b'}') => {
                            self.pos += 1;
                            return Ok(Json::Object(members));
                        }
                        _ => return Err(format!("expected ',' or '}}' at byte {}", self.pos)),
                    }
                }
            }
            Some(b'[') => {
                self.pos += 1;
                let mut items = Vec::new();
                self.ws();
                if self.peek() == Some(b']') {
                    self.pos += 1;
                    return Ok(Json::Array(items));
                }
                loop {
                    items.push(self.value(depth + 1)?);
                    self.ws();
                    match self.peek() {
                        Some(b',') => self.pos += 1,
                        Some(b']') => {
                            self.pos += 1;
                            return Ok(Json::Array(items));
                        }
                        _ => return Err(format!("expected ',' or ']' at byte {}", self.pos)),
                    }
                }
            }
            Some(b'"') => self.string().map(Json::String),
            Some(b't') => self.literal("true", Json::Bool(true)),
            Some(b'f') => self.literal("false", Json::Bool(false)),
            Some(b'n') => self.literal("null", Json::Null),
            Some(_) => {
                let start = self.pos;
                while self.pos < self.bytes.len()
                    && matches!(
                        self.bytes[self.pos],
                        b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E'
                    )
                {
                    self.pos += 1;
                }
                std::str::from_utf8(&self.bytes[start..self.pos])
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .map(Json::Number)
                    .ok_or_else(|| format!("bad value at byte {start}"))
            }
        }
    }
    fn string(&mut self) -> Result<String, String> {
        if self.peek() != Some(b'"') {
            return Err(format!("expected a string at byte {}", self.pos));
        }
        self.pos += 1;
        let mut out: Vec<u8> = Vec::new();
        loop {
            let Some(c) = self.peek() else {
                return Err("unterminated string".to_owned());
            };
            self.pos += 1;
            match c {
                b'"' => break,
                b'\\' => {
                    let Some(e) = self.peek() else {
                        return Err("unterminated escape".to_owned());
                    };
                    self.pos += 1;
                    let ch = match e {
                        b'n' => '\n',
                        b't' => '\t',
                        b'r' => '\r',
                        b'b' => '\u{8}',
                        b'f' => '\u{c}',
                        b'u' => {
                            let hex = self
                                .bytes
                                .get(self.pos..self.pos + 4)
                                .and_then(|h| std::str::from_utf8(h).ok())
                                .and_then(|h| u32::from_str_radix(h, 16).ok())
                                .ok_or("bad \\u escape")?;
                            self.pos += 4;
                            char::from_u32(hex).unwrap_or('\u{fffd}')
                        }
                        other => char::from(other),
                    };
                    let mut buf = [0_u8; 4];
                    out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
                }
                other => out.push(other),
            }
        }
        String::from_utf8(out).map_err(|_| "string is not UTF-8".to_owned())
    }
}

fn import_json(text: &str) -> Result<ImportedCalibration, ExportError> {
    let malformed = |reason: String| ExportError::Malformed {
        format: "json",
        reason,
    };
    let mut reader = JsonReader {
        bytes: text.as_bytes(),
        pos: 0,
    };
    let value = reader.value(0).map_err(malformed)?;
    reader.ws();
    if reader.pos != reader.bytes.len() {
        return Err(malformed(format!(
            "trailing characters at byte {}",
            reader.pos
        )));
    }
    let hard = value
        .get("hard_iron")
        .and_then(Json::numbers)
        .filter(|v| v.len() == 3)
        .ok_or_else(|| malformed("no \"hard_iron\": [x, y, z]".to_owned()))?;
    let soft_rows = match value.get("soft_iron") {
        Some(Json::Array(rows)) if rows.len() == 3 => rows
            .iter()
            .map(|r| r.numbers().filter(|v| v.len() == 3))
            .collect::<Option<Vec<Vec<f64>>>>(),
        _ => None,
    }
    .ok_or_else(|| malformed("no \"soft_iron\": 3 rows of 3 numbers".to_owned()))?;
    Ok(ImportedCalibration {
        hard_iron: Vector3::new(hard[0], hard[1], hard[2]),
        soft_iron: Matrix3::from_fn(|i, j| soft_rows[i][j]),
        field_strength: value.get("field_strength").and_then(Json::as_f64),
        model: value.get("model").and_then(Json::as_str).map(str::to_owned),
        units: value.get("units").and_then(Json::as_str).map(str::to_owned),
    })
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

    #[test]
    fn json_reader_handles_escapes_and_rejects_garbage() {
        let mut r = JsonReader {
            bytes: br#"{"a":[1,2.5e1,-3],"s":"x\"\u00e9\n","n":null,"t":true}"#,
            pos: 0,
        };
        let v = r.value(0).expect("valid");
        assert_eq!(
            v.get("a").and_then(Json::numbers),
            Some(vec![1.0, 25.0, -3.0])
        );
        assert_eq!(v.get("s").and_then(Json::as_str), Some("x\"é\n"));
        for bad in [
            "",
            "{",
            "[1,",
            "{\"a\" 1}",
            "\"abc",
            "[1e999]",
            &"[".repeat(1000),
        ] {
            let mut r = JsonReader {
                bytes: bad.as_bytes(),
                pos: 0,
            };
            assert!(r.value(0).is_err(), "{bad}");
        }
    }

    #[test]
    fn numbers_after_reads_c_and_matlab_literals() {
        assert_eq!(
            numbers_after("x = { 1.5f, -2e-3f, 3.0f };", "x =", 3),
            Some(vec![1.5, -0.002, 3.0])
        );
        assert_eq!(
            numbers_after("A = [1 2 3; 4 5 6; 7 8 9];", "A =", 9).map(|v| v.len()),
            Some(9)
        );
        assert_eq!(numbers_after("x = { 1, two }", "x =", 2), None);
        assert_eq!(numbers_after("x = { 1 }", "y =", 1), None);
        assert_eq!(numbers_after("x = 1e999", "x =", 1), None);
    }
}
