//! The JSON writer: the `imulab calibrate --json` object, one line, through `serde_json`.

use super::{MODEL_EQUATION, units_label};
use crate::calibration::CalibrationReport;
use serde::Serialize;
use serde_json::ser::{CharEscape, CompactFormatter, Formatter};
use std::io;

/// The object, in the order its keys are written.
#[derive(Serialize)]
struct Document<'a> {
    model: &'a str,
    equation: &'a str,
    hard_iron: [f64; 3],
    /// Row-major.
    soft_iron: [[f64; 3]; 3],
    field_strength: f64,
    units: &'a str,
    fit_error_percent: f64,
    inclination_deg: Option<f64>,
    samples_used: usize,
    coverage: DocumentCoverage,
    uncertainty: Option<DocumentUncertainty>,
    reason: &'a str,
    warnings: &'a [String],
}

/// `MotionCal`'s coverage metrics, percent.
#[derive(Serialize)]
#[expect(
    clippy::struct_field_names,
    reason = "the field names are the JSON keys, unit included"
)]
struct DocumentCoverage {
    gaps_percent: f64,
    variance_percent: f64,
    wobble_percent: f64,
}

/// One standard deviation of the hard iron and of the field strength (raw units).
#[derive(Serialize)]
struct DocumentUncertainty {
    hard_iron_sigma: [f64; 3],
    field_strength_sigma: f64,
}

/// `serde_json`'s compact layout, with the spelling the export has always had: every finite
/// number as Rust's `{:?}` writes it (the shortest decimal that reads back to the same `f64`,
/// in exponent form below 1e-4 and from 1e16; `serde_json`'s own writer switches at other
/// magnitudes, `0.00001` for `1e-5`), and every control character other than `\n`, `\r` and
/// `\t` as `\u00XX` (`serde_json` writes backspace and form feed as `\b` and `\f`). A number
/// that is not finite is `null`, as `serde_json` writes it.
struct ExportSpelling;

impl Formatter for ExportSpelling {
    fn write_f64<W: ?Sized + io::Write>(&mut self, writer: &mut W, value: f64) -> io::Result<()> {
        write!(writer, "{value:?}")
    }

    fn write_char_escape<W: ?Sized + io::Write>(
        &mut self,
        writer: &mut W,
        char_escape: CharEscape,
    ) -> io::Result<()> {
        match char_escape {
            CharEscape::Backspace => writer.write_all(b"\\u0008"),
            CharEscape::FormFeed => writer.write_all(b"\\u000c"),
            other => CompactFormatter.write_char_escape(writer, other),
        }
    }
}

/// The JSON export of `report`: the calibration, its units, fit error, inclination, coverage and
/// uncertainty, the model's equation, why the model was chosen and the warnings.
#[expect(
    clippy::expect_used,
    reason = "serialising structs of numbers and strings into a Vec<u8> cannot fail (the only \
              errors serde_json has are the writer's and non-string map keys)"
)]
pub(super) fn json(report: &CalibrationReport) -> Vec<u8> {
    let c = &report.calibration;
    let s = &c.soft_iron;
    let document = Document {
        model: c.model.as_str(),
        equation: MODEL_EQUATION,
        hard_iron: c.hard_iron.into(),
        soft_iron: std::array::from_fn(|i| [s[(i, 0)], s[(i, 1)], s[(i, 2)]]),
        field_strength: c.field_strength,
        units: units_label(report),
        fit_error_percent: c.fit_error_percent,
        inclination_deg: report.inclination.as_ref().map(|i| i.mean_rad.to_degrees()),
        samples_used: c.samples_used,
        coverage: DocumentCoverage {
            gaps_percent: report.coverage.gaps_percent,
            variance_percent: report.coverage.variance_percent,
            wobble_percent: report.coverage.wobble_percent,
        },
        uncertainty: report.uncertainty.as_ref().map(|u| DocumentUncertainty {
            hard_iron_sigma: u.hard_iron_sigma.into(),
            field_strength_sigma: u.field_strength_sigma,
        }),
        reason: &report.reason,
        warnings: &report.warnings,
    };
    let mut out = Vec::with_capacity(1024);
    document
        .serialize(&mut serde_json::Serializer::with_formatter(
            &mut out,
            ExportSpelling,
        ))
        .expect("writing JSON into a Vec<u8> cannot fail");
    out
}
