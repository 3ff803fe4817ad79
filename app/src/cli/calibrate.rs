//! `imulab calibrate`: magnetometer calibration of a recording or a headerless `x,y,z` dump,
//! printed as a summary, as one JSON object, or exported in another convention.
//!
//! Model everywhere: `m_cal = soft_iron · (m_raw − hard_iron)`. Units are the recording's: µT
//! for recordings with a known magnetometer unit, raw counts for headerless dumps (the
//! 22–67 µT plausibility check is then off, and `--field` is in counts too).

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use imulab_core::calibration::export::{self, ExportFormat};
use imulab_core::calibration::{
    CalibrateOptions, CalibrationReport, FieldCheck, FitModel, ModelChoice, SEND_CAL_ENABLE,
    calibrate, reject_raw_norm_outliers,
};
use imulab_core::formats::Recording;
use nalgebra::Vector3;

use super::common::{export_choice, note_read_warnings, write_stdout_bytes};

/// What `imulab calibrate` was asked to do.
#[expect(
    clippy::doc_markdown,
    reason = "the field docs are clap's --help text: plain words, not Markdown"
)]
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct CalibrateArgs {
    /// The recording (any supported format, optionally gzip-compressed) or x,y,z dump.
    pub file: PathBuf,
    /// The fit: auto, 4, 7, 10 (NXP, robustly refined), ellipsoid (Magneto's procedure:
    /// 2σ |m| rejection, Li–Griffiths fit, no refinement) or joint (with the accelerometer).
    #[arg(long, default_value = "auto")]
    pub model: String,
    /// Known field strength (Magneto's Hm), in the readings' units (µT, or counts for a
    /// raw dump): the soft iron is scaled so that |m_cal| equals it.
    #[arg(long, value_name = "UT")]
    pub field: Option<f64>,
    /// Print one JSON object instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Export format: json, c-header, motioncal (68-byte binary packet), fusion, matlab,
    /// magneto. Written to --out, or to stdout (binary only if stdout is not a terminal).
    #[arg(long, value_name = "FORMAT")]
    pub export: Option<String>,
    /// The export's output file (`-` for stdout).
    #[arg(long, value_name = "FILE", requires = "export")]
    pub out: Option<PathBuf>,
}

/// Parses `--model`.
pub fn parse_model(name: &str) -> Result<ModelChoice, String> {
    Ok(match name.trim().to_ascii_lowercase().as_str() {
        "auto" => ModelChoice::Auto,
        "4" => ModelChoice::Fixed(FitModel::Four),
        "7" => ModelChoice::Fixed(FitModel::Seven),
        "10" => ModelChoice::Fixed(FitModel::Ten),
        "ellipsoid" => ModelChoice::Fixed(FitModel::Ellipsoid),
        "joint" => ModelChoice::Fixed(FitModel::Joint),
        other => {
            return Err(format!(
                "unknown --model {other:?}: use auto, 4, 7, 10, ellipsoid or joint"
            ));
        }
    })
}

/// The readings `calibrate` gets from a recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Readings {
    /// Magnetometer readings (µT, or counts when `units_are_ut` is false).
    pub mag: Vec<Vector3<f64>>,
    /// Accelerometer readings paired with `mag` (m/s²), when every magnetometer reading has one.
    pub accel: Option<Vec<Vector3<f64>>>,
    /// Whether the magnetometer unit is µT (false: unscaled counts of a headerless dump).
    pub units_are_ut: bool,
    /// Repeated (sample-and-hold) magnetometer readings left out.
    pub held_skipped: usize,
}

/// Takes the magnetometer readings (and the accelerometer's, if every magnetometer sample has
/// one) out of a recording. A sample-and-hold magnetometer's repeated readings are counted once.
pub fn readings(recording: &Recording) -> Readings {
    let held = recording
        .sample_and_hold
        .mag
        .as_ref()
        .is_some_and(|h| h.sample_and_hold);
    // Sized once: growing by doubling would fault in and copy each buffer's pages again.
    let mut mag = Vec::with_capacity(recording.samples.len());
    let mut accel = Vec::with_capacity(recording.samples.len());
    let mut all_have_accel = true;
    let mut held_skipped = 0;
    let mut previous: Option<Vector3<f64>> = None;
    for s in &recording.samples {
        let Some(m) = s.mag_ut else { continue };
        if held && previous == Some(m) {
            held_skipped += 1;
            continue;
        }
        previous = Some(m);
        mag.push(m);
        match s.accel_m_per_s2 {
            Some(a) => accel.push(a),
            None => all_have_accel = false,
        }
    }
    Readings {
        accel: (all_have_accel && !mag.is_empty()).then_some(accel),
        mag,
        units_are_ut: recording.mag_is_scaled(),
        held_skipped,
    }
}

/// Runs the calibration on readings with the CLI's options.
pub fn run_calibration(
    readings: &Readings,
    model: ModelChoice,
    field: Option<f64>,
) -> Result<CalibrationReport, String> {
    if readings.mag.is_empty() {
        return Err("no magnetometer readings".to_owned());
    }
    if let Some(f) = field
        && !(f.is_finite() && f > 0.0)
    {
        return Err(format!("--field must be a finite value > 0, got {f}"));
    }
    if model == ModelChoice::Fixed(FitModel::Joint) && readings.accel.is_none() {
        return Err(
            "--model joint needs accelerometer readings with every magnetometer reading".to_owned(),
        );
    }
    let mut options = CalibrateOptions {
        model,
        field_strength: field,
        units_are_ut: readings.units_are_ut,
        ..CalibrateOptions::default()
    };
    if model != ModelChoice::Fixed(FitModel::Ellipsoid) {
        return calibrate(&readings.mag, readings.accel.as_deref(), &options)
            .map_err(|e| e.to_string());
    }
    // Magneto's procedure: reject |m_raw| more than 2σ from the mean, fit, no refinement.
    let (kept, rejected) = reject_raw_norm_outliers(&readings.mag, MAGNETO_REJECTION_SIGMA);
    let accel: Option<Vec<Vector3<f64>>> = readings.accel.as_ref().map(|a| {
        a.iter()
            .enumerate()
            .filter(|(i, _)| rejected.binary_search(i).is_err())
            .map(|(_, v)| *v)
            .collect()
    });
    options.robust = None;
    let mut report = calibrate(&kept, accel.as_deref(), &options).map_err(|e| e.to_string())?;
    // Indices back into the input.
    let kept_index: Vec<usize> = (0..readings.mag.len())
        .filter(|i| rejected.binary_search(i).is_err())
        .collect();
    let mut all: Vec<usize> = report
        .rejected
        .iter()
        .filter_map(|&k| kept_index.get(k).copied())
        .chain(rejected.iter().copied())
        .collect();
    all.sort_unstable();
    all.dedup();
    report.rejected = all;
    let _ = write!(
        report.reason,
        " Magneto's procedure: {} readings more than {MAGNETO_REJECTION_SIGMA}σ from the mean |m_raw| rejected, no geometric refinement.",
        rejected.len()
    );
    Ok(report)
}

/// Magneto's rejection level used with `--model ellipsoid` (`|m_raw|` more than this many
/// standard deviations from the mean is dropped, as Magneto's "reject if > d·sigma" with d = 2).
pub const MAGNETO_REJECTION_SIGMA: f64 = 2.0;

fn pass(value: f64, limit: f64) -> &'static str {
    if value < limit { "ok" } else { "too high" }
}

/// The text summary printed by default.
pub fn summary(report: &CalibrationReport, readings: &Readings) -> String {
    let c = &report.calibration;
    let u = export::units_label(report);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "model: {} ({} parameters)",
        c.model.as_str(),
        c.model.parameter_count()
    );
    let _ = writeln!(s, "reason: {}", report.reason);
    let _ = writeln!(s, "equation: {}", export::MODEL_EQUATION);
    let sig = report.uncertainty.as_ref();
    let _ = write!(
        s,
        "hard iron: [{:.3}, {:.3}, {:.3}] {u}",
        c.hard_iron.x, c.hard_iron.y, c.hard_iron.z
    );
    if let Some(sig) = sig {
        let h = sig.hard_iron_sigma;
        let _ = write!(s, " (1σ {:.3}, {:.3}, {:.3})", h.x, h.y, h.z);
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "soft iron (dimensionless, det {:.4}):",
        c.soft_iron.determinant()
    );
    for i in 0..3 {
        let _ = writeln!(
            s,
            "  [{:9.6}, {:9.6}, {:9.6}]",
            c.soft_iron[(i, 0)],
            c.soft_iron[(i, 1)],
            c.soft_iron[(i, 2)]
        );
    }
    let _ = write!(s, "field strength |m_cal|: {:.3} {u}", c.field_strength);
    if (c.field_strength - c.raw_field_strength).abs() > 1e-9 * c.raw_field_strength.abs() {
        let _ = write!(s, " (given; fitted B {:.3} {u})", c.raw_field_strength);
    } else if let Some(sig) = sig {
        let _ = write!(s, " (1σ {:.3})", sig.field_strength_sigma);
    }
    let _ = writeln!(s);
    match report.field_check {
        Some(FieldCheck::Plausible) => {
            let _ = writeln!(s, "field check: plausible (22–67 µT on Earth)");
        }
        Some(FieldCheck::TooWeak) => {
            let _ = writeln!(s, "field check: below 22 µT");
        }
        Some(FieldCheck::TooStrong) => {
            let _ = writeln!(s, "field check: above 67 µT");
        }
        Some(FieldCheck::Invalid) => {
            let _ = writeln!(s, "field check: not finite");
        }
        None => {
            let _ = writeln!(s, "field check: off (units are raw counts)");
        }
    }
    let cov = &report.coverage;
    let t = SEND_CAL_ENABLE;
    let _ = writeln!(
        s,
        "fit error: {:.2} % (MotionCal Send Cal < {} %: {})",
        c.fit_error_percent,
        t.fit_error_percent,
        pass(c.fit_error_percent, t.fit_error_percent)
    );
    let _ = writeln!(
        s,
        "coverage: gaps {:.1} % (< {}: {}), variance {:.2} % (< {}: {}), wobble {:.2} % (< {}: {})",
        cov.gaps_percent,
        t.gaps_percent,
        pass(cov.gaps_percent, t.gaps_percent),
        cov.variance_percent,
        t.variance_percent,
        pass(cov.variance_percent, t.variance_percent),
        cov.wobble_percent,
        t.wobble_percent,
        pass(cov.wobble_percent, t.wobble_percent)
    );
    let _ = writeln!(
        s,
        "MotionCal would {}enable Send Cal",
        if cov.send_cal_ready(c.fit_error_percent) {
            ""
        } else {
            "not "
        }
    );
    match &report.inclination {
        Some(i) => {
            let _ = writeln!(
                s,
                "inclination: {:.2}° (spread {:.2}° over {} readings)",
                i.mean_rad.to_degrees(),
                i.std_rad.to_degrees(),
                i.count
            );
        }
        None => {
            let _ = writeln!(s, "inclination: – (no accelerometer)");
        }
    }
    let _ = writeln!(
        s,
        "readings: {} used of {} ({} rejected{})",
        c.samples_used,
        readings.mag.len(),
        report.rejected.len(),
        if readings.held_skipped > 0 {
            format!(
                "; {} sample-and-hold repeats skipped",
                readings.held_skipped
            )
        } else {
            String::new()
        }
    );
    let fits: Vec<String> = report
        .candidates
        .iter()
        .map(|(m, r)| match r {
            Ok(e) => format!("{} {e:.2} %", m.as_str()),
            Err(_) => format!("{} failed", m.as_str()),
        })
        .collect();
    let _ = writeln!(s, "algebraic fit errors: {}", fits.join(", "));
    for w in &report.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    s
}

fn with_newline(mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.last() != Some(&b'\n') {
        bytes.push(b'\n');
    }
    bytes
}

/// `imulab calibrate`.
pub fn run(args: &CalibrateArgs) -> Result<(), String> {
    let model = parse_model(&args.model)?;
    let (format, export_to_stdout) = export_choice(
        args.export.as_deref(),
        args.out.as_deref(),
        args.json,
        ExportFormat::from_name,
        &ExportFormat::ALL.map(ExportFormat::name),
    )?;
    if export_to_stdout
        && format.is_some_and(ExportFormat::is_binary)
        && std::io::stdout().is_terminal()
    {
        return Err(
            "the motioncal export is binary: give --out FILE or redirect stdout".to_owned(),
        );
    }
    let path: &Path = &args.file;
    let recording = crate::platform::read_and_parse(path, |_| {})
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let readings = readings(&recording);
    let report = run_calibration(&readings, model, args.field)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if let Some(format) = format {
        let bytes = export::export(&report, format)
            .map_err(|e| format!("{}: {e}: nothing written", path.display()))?;
        let Some(out) = args.out.as_deref().filter(|p| *p != "-") else {
            let bytes = if format.is_binary() {
                bytes
            } else {
                with_newline(bytes)
            };
            return write_stdout_bytes(&bytes);
        };
        std::fs::write(out, &bytes).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
        eprintln!(
            "wrote the {} export ({}) to {} ({} bytes)",
            format.name(),
            format.equation(),
            out.display(),
            bytes.len()
        );
    }
    let written = if args.json {
        let json = export::export(&report, ExportFormat::Json)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        write_stdout_bytes(&with_newline(json))
    } else {
        write_stdout_bytes(summary(&report, &readings).as_bytes())
    };
    if written.is_ok() {
        note_read_warnings(path, &recording);
    }
    written
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn models_parse_and_unknown_ones_are_one_line_errors() {
        assert_eq!(parse_model("auto"), Ok(ModelChoice::Auto));
        assert_eq!(parse_model("10"), Ok(ModelChoice::Fixed(FitModel::Ten)));
        assert_eq!(
            parse_model("Ellipsoid"),
            Ok(ModelChoice::Fixed(FitModel::Ellipsoid))
        );
        let e = parse_model("9").expect_err("unknown");
        assert!(!e.contains('\n'));
    }

    #[test]
    fn empty_readings_and_bad_field_are_errors() {
        let r = Readings::default();
        assert!(run_calibration(&r, ModelChoice::Auto, None).is_err());
        let r = Readings {
            mag: vec![Vector3::new(1.0, 2.0, 3.0); 50],
            ..Readings::default()
        };
        assert!(run_calibration(&r, ModelChoice::Auto, Some(-1.0)).is_err());
        assert!(run_calibration(&r, ModelChoice::Fixed(FitModel::Joint), None).is_err());
        // One cluster: a clear error, not a panic.
        assert!(run_calibration(&r, ModelChoice::Auto, None).is_err());
    }
}
