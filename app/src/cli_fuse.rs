//! `imulab fuse`: run a filter of the family over a recording and write the orientation of
//! every sample as CSV `Time (s),W,X,Y,Z` (Hamilton quaternion `earth_from_body`, scalar first,
//! in the chosen earth frame, NED by default); `imulab fuse --list` describes the filters.
//!
//! The recording is read whole ([`crate::platform::read_and_parse`]: any supported format,
//! optionally gzip-compressed), the filter runs over it in file order
//! ([`imulab_core::filter::run_filter_remapped`]), one output row per input sample. A filter
//! that needs a sensor the recording lacks is an error; a 9D-capable filter on a recording
//! without magnetometer runs 6D with a warning.

use std::fmt::Write as _;
use std::path::PathBuf;

use imulab_core::filter::{
    self, DEFAULT_FILTER, EarthFrame, FILTERS, FilterError, FilterSpec, SensorRemap,
};
use imulab_core::formats::{ImuSample, Sensors};
use nalgebra::UnitQuaternion;

use crate::cli::write_stdout;

/// `imulab fuse`'s arguments.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FuseArgs {
    /// The recording (required unless `list`).
    pub file: Option<PathBuf>,
    /// The filter's name (default [`DEFAULT_FILTER`]).
    pub filter: Option<String>,
    /// Describe the filters instead of fusing.
    pub list: bool,
    /// Output earth frame: `ned`, `enu` or `nwu`.
    pub frame: String,
    /// Run 6D: do not use the magnetometer.
    pub no_mag: bool,
    /// Offline (forward–backward) smoothing over the whole file.
    pub offline: bool,
    /// The CSV file to write (`None` or `-`: standard output; `.gz`: gzip-compressed).
    pub out: Option<PathBuf>,
}

/// Which sensors a filter reads, as words (`"gyro, accel, mag optional"`).
pub fn needs_text(spec: &FilterSpec) -> String {
    let n = spec.needs;
    let mut parts = Vec::new();
    if n.gyro {
        parts.push("gyro");
    }
    if n.accel {
        parts.push("accel");
    }
    if n.mag_required {
        parts.push("mag");
    } else if n.mag_optional {
        parts.push("mag optional (9D; 6D with --no-mag)");
    }
    parts.join(", ")
}

/// The text of `imulab fuse --list`: every filter's name, label, summary, needs and parameters
/// (name, value = default, unit, range, what it does).
pub fn list_text() -> String {
    let mut s = String::new();
    for spec in FILTERS {
        let default = if spec.name == DEFAULT_FILTER {
            " (default)"
        } else {
            ""
        };
        let _ = writeln!(s, "{} — {}{default}", spec.name, spec.label);
        let _ = writeln!(s, "  {}", spec.summary);
        let _ = writeln!(s, "  needs: {}", needs_text(spec));
        if let Ok(f) = filter::build_filter(spec.name, true) {
            for p in f.parameters() {
                let unit = if p.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", p.unit)
                };
                let _ = writeln!(
                    s,
                    "  {} = {}{unit} (range {} to {}): {}",
                    p.name, p.default, p.min, p.max, p.doc
                );
            }
        }
    }
    s
}

/// Whether `sensors` has what `spec` needs (with `use_mag` asked for): the error names the
/// first missing sensor.
pub fn check_sensors(spec: &FilterSpec, sensors: Sensors, no_mag: bool) -> Result<(), String> {
    let missing = |sensor| FilterError::MissingSensor {
        filter: spec.name,
        sensor,
    };
    if spec.needs.gyro && !sensors.gyro {
        return Err(missing("gyroscope").to_string());
    }
    if spec.needs.accel && !sensors.accel {
        return Err(missing("accelerometer").to_string());
    }
    if spec.needs.mag_required {
        if no_mag {
            return Err(format!(
                "filter `{}` needs the magnetometer; --no-mag cannot be used with it",
                spec.name
            ));
        }
        if !sensors.mag {
            return Err(missing("magnetometer").to_string());
        }
    }
    Ok(())
}

/// The CSV text: header `Time (s),W,X,Y,Z`, one row per sample, quaternion scalar first with 9
/// decimals.
pub fn csv_text(samples: &[ImuSample], orientations: &[UnitQuaternion<f64>]) -> String {
    let mut s = String::with_capacity(32 + samples.len() * 64);
    s.push_str("Time (s),W,X,Y,Z\n");
    for (sample, q) in samples.iter().zip(orientations) {
        // nalgebra stores [i, j, k, w]: name the components, never index them.
        let _ = writeln!(
            s,
            "{},{:.9},{:.9},{:.9},{:.9}",
            sample.time_secs, q.w, q.i, q.j, q.k
        );
    }
    s
}

/// Run `imulab fuse`.
pub fn run(args: &FuseArgs) -> Result<(), String> {
    if args.list {
        return write_stdout(list_text().trim_end());
    }
    let Some(file) = &args.file else {
        return Err("give a recording to fuse (or --list)".to_owned());
    };
    let frame = EarthFrame::parse(&args.frame)
        .ok_or_else(|| format!("unknown --frame `{}`: use ned, enu or nwu", args.frame))?;
    let name = args.filter.as_deref().unwrap_or(DEFAULT_FILTER);
    let spec = filter::filter_spec(name).map_err(|e| e.to_string())?;
    let recording = crate::platform::read_and_parse(file, |_| {})
        .map_err(|e| format!("{}: {e}", file.display()))?;
    if recording.samples.is_empty() {
        return Err(format!("{}: no samples", file.display()));
    }
    check_sensors(spec, recording.sensors, args.no_mag)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    let use_mag = !args.no_mag && recording.sensors.mag;
    if spec.needs.mag_optional && !args.no_mag && !recording.sensors.mag {
        eprintln!(
            "imulab: warning: {} has no magnetometer: `{}` runs 6D (heading drifts)",
            file.display(),
            spec.name
        );
    }
    let (orientations, stats) = if args.offline {
        // Forward-backward over the whole recording (NED), then into the chosen frame.
        let ned = filter::offline::smooth(spec.name, use_mag, &recording.samples)
            .map_err(|e| e.to_string())?;
        let orientations: Vec<_> = ned.into_iter().map(|q| frame.from_ned(q)).collect();
        (orientations, filter::FilterStats::default())
    } else {
        let mut f = filter::build_filter(spec.name, use_mag).map_err(|e| e.to_string())?;
        let orientations =
            filter::run_filter_remapped(&mut *f, &recording.samples, &SensorRemap::IDENTITY, frame);
        (orientations, f.stats())
    };
    let csv = csv_text(&recording.samples, &orientations);
    let mode = if spec.needs.mag_required || (spec.needs.mag_optional && use_mag) {
        "magnetometer used"
    } else {
        "no magnetometer"
    };
    let summary = format!(
        "fused {} samples with {}{} ({mode}), earth frame {}; skipped: {} non-finite gyro, {} bad \
         time steps; ignored: {} accelerometer, {} magnetometer readings",
        recording.samples.len(),
        spec.name,
        if args.offline { " offline" } else { "" },
        frame.name().to_uppercase(),
        stats.skipped_non_finite,
        stats.skipped_bad_dt,
        stats.rejected_accel,
        stats.rejected_mag
    );
    match &args.out {
        None => write_stdout(csv.trim_end())?,
        Some(out) if out.as_os_str() == "-" => write_stdout(csv.trim_end())?,
        Some(out) => {
            let gz = out
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
            let bytes = if gz {
                imulab_core::formats::write::gzip(csv.as_bytes())
            } else {
                csv.into_bytes()
            };
            std::fs::write(out, &bytes)
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
        }
    }
    eprintln!("{summary}");
    Ok(())
}
