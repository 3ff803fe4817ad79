//! What several subcommands share: writing to standard output, the note about a file's read
//! warnings, and the live pipeline the serial subcommands read a device through.

use std::io::Write as _;
use std::time::Duration;

use crate::live::{LivePipeline, PipelineOptions};

/// Pause between polls of a serial device when nothing arrived.
pub const IDLE_POLL: Duration = Duration::from_millis(2);

/// After a command that read `file` succeeded: one line on stderr when reading it gave
/// warnings (a truncated gzip, skipped rows, …), so that `fuse` and `calibrate` do not pass
/// over them silently; `imulab info` lists them all.
pub fn note_read_warnings(file: &std::path::Path, recording: &imulab_core::formats::Recording) {
    if let Some(first) = recording.warnings.first() {
        eprintln!(
            "imulab: warning: {}: {} warning(s) while reading it, the first: {}; `imulab info` \
             lists them",
            file.display(),
            recording.warnings_total,
            first.replace('\n', " ")
        );
    }
}

/// Print `text` and a line end to stdout; a closed pipe (`imulab info f | head`) is not an
/// error.
pub fn write_stdout(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    stdout_result(writeln!(out, "{text}").and_then(|()| out.flush()))
}

/// Write `bytes` to stdout as they are (an export, possibly binary); a closed pipe is not an
/// error.
pub fn write_stdout_bytes(bytes: &[u8]) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    stdout_result(out.write_all(bytes).and_then(|()| out.flush()))
}

/// A write to stdout as the commands report it.
fn stdout_result(written: std::io::Result<()>) -> Result<(), String> {
    match written {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write to stdout: {e}"))
        }
        _ => Ok(()),
    }
}

/// The pipeline the serial subcommands read a device through: no calibration applied (what
/// they write keeps the magnetometer raw).
pub fn serial_pipeline(rate_hz: Option<f64>) -> LivePipeline {
    LivePipeline::new(PipelineOptions {
        assumed_rate_hz: rate_hz,
        apply_live_calibration: false,
        ..PipelineOptions::default()
    })
}

/// Today's date (UTC, from the system clock) as `YYYY-MM-DD` and as a decimal year, for the
/// World Magnetic Model's default date.
pub fn today_utc() -> (String, f64) {
    let (y, m, d) = crate::platform::today_utc();
    // A date the conversion gave always exists.
    let year = imulab_core::geomag::decimal_year(y, m, d).unwrap_or(f64::from(y));
    (format!("{y:04}-{m:02}-{d:02}"), year)
}

/// The World Magnetic Model's field at `location` on `date` (`YYYY-MM-DD`; `None`: today, UTC),
/// with the date as text; a date outside the model's years is warned about on stderr.
pub fn model_field(
    location: &imulab_core::geomag::Location,
    date: Option<&str>,
) -> Result<(imulab_core::geomag::ModelField, String), String> {
    use imulab_core::geomag;
    let (date, year) = match date {
        Some(d) => (
            d.trim().to_owned(),
            geomag::parse_date(d).map_err(|_| format!("--date {d:?} is not YYYY-MM-DD"))?,
        ),
        None => today_utc(),
    };
    let field = geomag::wmm2025(location, year).map_err(|e| e.to_string())?;
    if let Some(warning) = field.date_warning() {
        eprintln!("imulab: warning: {warning}");
    }
    Ok((field, date))
}

/// The export a calibrating command was asked for by `--export NAME`, `--out PATH` and
/// `--json`: the format (`from_name` reads a name, `names` lists them for the error) and
/// whether it goes to standard output (no `--out`, or `--out -`). Refuses `--out` without
/// `--export`, and `--json` with an export to standard output (both would write there).
pub fn export_choice<F>(
    export: Option<&str>,
    out: Option<&std::path::Path>,
    json: bool,
    from_name: impl Fn(&str) -> Option<F>,
    names: &[&str],
) -> Result<(Option<F>, bool), String> {
    let format = export
        .map(|name| {
            from_name(name).ok_or_else(|| {
                format!("unknown --export {name:?}: use one of {}", names.join(", "))
            })
        })
        .transpose()?;
    if out.is_some() && format.is_none() {
        return Err("--out needs --export FORMAT".to_owned());
    }
    let to_stdout = format.is_some() && out.is_none_or(|p| p.as_os_str() == "-");
    if to_stdout && json {
        return Err("--json and --export both write to stdout: give --out FILE".to_owned());
    }
    Ok((format, to_stdout))
}
