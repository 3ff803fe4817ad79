//! ADAPTER — temporary, to be replaced at merge by the lead.
//!
//! Once `imulab_core::calibration::export` (branch calcli) is on main, replace this whole file
//! with:
//!
//! ```ignore
//! //! The export formats: core's `imulab_core::calibration::export`.
//! pub use imulab_core::calibration::export::{ExportFormat, export};
//! ```
//!
//! Until then this mirrors that interface (`ExportFormat::{ALL, name, file_name, is_binary,
//! equation}`, `export(report, format) -> Vec<u8>`) with a local fallback that writes the JSON
//! and the C header itself; the other formats return no bytes and the UI disables their buttons.

use imulab_core::calibration::CalibrationReport;
use std::fmt::Write as _;

/// An export format (mirror of core's `ExportFormat`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExportFormat {
    /// The `imulab calibrate --json` object.
    Json,
    /// A C header with `static const float` arrays.
    CHeader,
    /// `MotionCal`'s 68-byte binary calibration packet.
    MotionCal,
    /// x-io Fusion's initialisers.
    Fusion,
    /// A MATLAB script with `magcal`'s `A`, `b`, `expmfs`.
    Matlab,
    /// Magneto's `B` and `Ainv`.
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

    /// The CLI name.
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

    /// Suggested file name.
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

    /// Whether the export is binary.
    pub fn is_binary(self) -> bool {
        self == Self::MotionCal
    }

    /// The format's own form of the model.
    pub fn equation(self) -> &'static str {
        match self {
            Self::Json | Self::CHeader | Self::MotionCal => {
                "m_cal = soft_iron · (m_raw − hard_iron)"
            }
            Self::Fusion => "m_c = S·(m − h)",
            Self::Matlab => "C = (D − b)·A (row vectors; A = soft_ironᵀ)",
            Self::Magneto => "Hcalc = Ainv·(H − B)",
        }
    }
}

/// `report` in `format` (fallback: JSON and C header only; other formats give no bytes).
pub fn export(report: &CalibrationReport, format: ExportFormat) -> Vec<u8> {
    match format {
        ExportFormat::Json => json(report).into_bytes(),
        ExportFormat::CHeader => c_header(report).into_bytes(),
        _ => Vec::new(),
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".to_owned()
    }
}

fn json(r: &CalibrationReport) -> String {
    let c = &r.calibration;
    let v3 = |v: &nalgebra::Vector3<f64>| format!("[{},{},{}]", num(v.x), num(v.y), num(v.z));
    let s = &c.soft_iron;
    let row = |i: usize| format!("[{},{},{}]", num(s[(i, 0)]), num(s[(i, 1)]), num(s[(i, 2)]));
    let units = if r.field_check.is_some() {
        "uT"
    } else {
        "counts"
    };
    let incl = r
        .inclination
        .map_or_else(|| "null".to_owned(), |i| num(i.mean_rad.to_degrees()));
    let (hs, fs) = r.uncertainty.as_ref().map_or_else(
        || ("null".to_owned(), "null".to_owned()),
        |u| (v3(&u.hard_iron_sigma), num(u.field_strength_sigma)),
    );
    let warnings: Vec<String> = r
        .warnings
        .iter()
        .map(|w| format!("\"{}\"", w.replace('\\', "\\\\").replace('"', "\\\"")))
        .collect();
    format!(
        "{{\"model\":\"{}\",\"hard_iron\":{},\"soft_iron\":[{},{},{}],\"field_strength\":{},\
         \"units\":\"{units}\",\"fit_error_percent\":{},\"inclination_deg\":{incl},\
         \"samples_used\":{},\"coverage\":{{\"gaps_percent\":{},\"variance_percent\":{},\
         \"wobble_percent\":{}}},\"uncertainty\":{{\"hard_iron_sigma\":{hs},\
         \"field_strength_sigma\":{fs}}},\"warnings\":[{}]}}\n",
        c.model.as_str(),
        v3(&c.hard_iron),
        row(0),
        row(1),
        row(2),
        num(c.field_strength),
        num(c.fit_error_percent),
        c.samples_used,
        num(r.coverage.gaps_percent),
        num(r.coverage.variance_percent),
        num(r.coverage.wobble_percent),
        warnings.join(",")
    )
}

fn c_header(r: &CalibrationReport) -> String {
    let c = &r.calibration;
    #[allow(clippy::cast_possible_truncation)]
    let f = |v: f64| format!("{:?}f", v as f32);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "/* imulab magnetometer calibration ({} model).",
        c.model.as_str()
    );
    let _ = writeln!(out, " * m_cal = soft_iron * (m_raw - hard_iron) */");
    let _ = writeln!(out, "#ifndef IMULAB_MAG_CAL_H\n#define IMULAB_MAG_CAL_H");
    let _ = writeln!(
        out,
        "static const float imulab_mag_hard_iron[3] = {{{}, {}, {}}};",
        f(c.hard_iron.x),
        f(c.hard_iron.y),
        f(c.hard_iron.z)
    );
    let _ = writeln!(out, "static const float imulab_mag_soft_iron[3][3] = {{");
    for i in 0..3 {
        let s = &c.soft_iron;
        let _ = writeln!(
            out,
            "    {{{}, {}, {}}},",
            f(s[(i, 0)]),
            f(s[(i, 1)]),
            f(s[(i, 2)])
        );
    }
    let _ = writeln!(out, "}};");
    let _ = writeln!(
        out,
        "static const float imulab_mag_field_strength = {};",
        f(c.field_strength)
    );
    let _ = writeln!(out, "#endif");
    out
}
