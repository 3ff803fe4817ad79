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
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use imulab_core::filter::{
    self, DEFAULT_FILTER, EarthFrame, FILTERS, FilterError, FilterSpec, SensorRemap,
};
use imulab_core::formats::write::write_orientation_csv;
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

/// Stream the CSV (header `Time (s),W,X,Y,Z`, one row per sample, the time as the shortest
/// decimal that reads back exactly, the quaternion scalar first with 9 decimals: each component
/// within 5·10⁻¹⁰) into `writer`, formatted with [`imulab_core::formats::numfmt`] (the bytes
/// `format!` would write, about ten times faster) a megabyte at a time.
pub fn write_csv<W: std::io::Write>(
    writer: &mut W,
    samples: &[ImuSample],
    orientations: &[UnitQuaternion<f64>],
) -> std::io::Result<()> {
    write_orientation_csv(writer, samples.iter().map(|s| s.time_secs), orientations)
}

/// Write the CSV to `out` (`None` or `-`: standard output; a `.gz` name: gzip-compressed).
fn write_output(
    out: Option<&Path>,
    samples: &[ImuSample],
    orientations: &[UnitQuaternion<f64>],
) -> Result<(), String> {
    let Some(path) = out.filter(|p| p.as_os_str() != "-") else {
        let mut stdout = std::io::stdout().lock();
        return match write_csv(&mut stdout, samples, orientations).and_then(|()| stdout.flush()) {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                Err(format!("cannot write to stdout: {e}"))
            }
            _ => Ok(()),
        };
    };
    let cannot = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let file = std::fs::File::create(path).map_err(cannot)?;
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    if gz {
        let mut encoder = flate2::write::GzEncoder::new(
            std::io::BufWriter::with_capacity(1 << 20, file),
            flate2::Compression::default(),
        );
        write_csv(&mut encoder, samples, orientations).map_err(cannot)?;
        encoder.finish().and_then(|mut w| w.flush()).map_err(cannot)
    } else {
        // write_csv hands over megabyte chunks: no BufWriter needed.
        let mut file = file;
        write_csv(&mut file, samples, orientations).map_err(cannot)?;
        file.flush().map_err(cannot)
    }
}

/// With `IMULAB_FUSE_TIMINGS` set, the stage times go to stderr (for
/// `benches/fusion/fuse_vs_python.sh`).
struct StageClock {
    on: bool,
    last: Instant,
    stages: Vec<(&'static str, f64)>,
}

impl StageClock {
    fn new() -> Self {
        Self {
            on: std::env::var_os("IMULAB_FUSE_TIMINGS").is_some(),
            last: Instant::now(),
            stages: Vec::new(),
        }
    }

    fn lap(&mut self, stage: &'static str) {
        if self.on {
            let now = Instant::now();
            self.stages
                .push((stage, now.duration_since(self.last).as_secs_f64()));
            self.last = now;
        }
    }

    /// One JSON object, e.g. `{"read": 0.41, "filter": 0.30, "write": 0.05}`.
    fn report(&self) {
        if self.on {
            let fields: Vec<String> = self
                .stages
                .iter()
                .map(|(k, v)| format!("\"{k}\": {v:.4}"))
                .collect();
            eprintln!("{{{}}}", fields.join(", "));
        }
    }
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
    let mut clock = StageClock::new();
    let recording = crate::platform::read_and_parse(file, |_| {})
        .map_err(|e| format!("{}: {e}", file.display()))?;
    if recording.samples.is_empty() {
        return Err(format!("{}: no samples", file.display()));
    }
    check_sensors(spec, recording.sensors, args.no_mag)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    clock.lap("read");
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
    clock.lap("filter");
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
    write_output(args.out.as_deref(), &recording.samples, &orientations)?;
    clock.lap("write");
    eprintln!("{summary}");
    crate::cli::note_read_warnings(file, &recording);
    clock.report();
    Ok(())
}
