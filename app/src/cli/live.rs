//! `imulab ports`, `imulab record` and `imulab send-cal`: live serial devices from the command
//! line, through the same [`LivePipeline`], [`Recorder`] and [`SendCal`] as the GUI, driven by
//! a `std::time` clock (polling every few milliseconds; the port is read on its own thread).
//!
//! Exit codes (see [`crate::cli::run`]): 0 on success; 1 with a one-line cause otherwise. In
//! particular `record` exits 1 when the device goes away (or stays silent for
//! [`NO_DATA_TIMEOUT_SECS`]) before the requested length, after writing what arrived: the
//! file is usable, but it is not what was asked for. `send-cal` exits 0 only when the device's
//! `Cal1:`/`Cal2:` echo confirms the packet.

// Bytes from devices and files reach this module: no indexing (issue 7); tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use imulab_core::calibration::export::{self, ExportFormat};
use imulab_core::formats::FormatKind;

use crate::cli::write_stdout;

use crate::live::{
    self, LivePipeline, MAX_RECORDED_SAMPLES, PipelineOptions, Recorder, SendCal, SendCalOptions,
    SendCalState, SourceRequest, SourceState,
};

/// `record` gives up when no byte arrived for this long, seconds.
pub const NO_DATA_TIMEOUT_SECS: f64 = 10.0;

/// Pause between polls when nothing arrived.
const IDLE_POLL: Duration = Duration::from_millis(2);

/// Lines not understood that `record` quotes on stderr.
const UNPARSED_EXAMPLES: usize = 3;

/// `imulab record`'s arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordArgs {
    /// Port path or name.
    pub port: String,
    /// Bits per second.
    pub baud: u32,
    /// Stop after this long, seconds.
    pub seconds: Option<f64>,
    /// Stop after this many samples.
    pub samples: Option<usize>,
    /// Rate assumed for lines without timestamps (`MotionCal` `Raw:`), Hz.
    pub rate_hz: Option<f64>,
    /// The x-io CSV file to write.
    pub out: PathBuf,
}

/// `imulab send-cal`'s arguments.
#[derive(Clone, Debug, PartialEq)]
pub struct SendCalArgs {
    /// Port path or name.
    pub port: String,
    /// Bits per second.
    pub baud: u32,
    /// The calibration, as `imulab calibrate --json` prints it.
    pub calibration: PathBuf,
    /// Seconds to wait for the echo.
    pub timeout_secs: f64,
}

/// `imulab ports`: one `path  description` line per port, or a JSON array of
/// `{"path":…,"description":…}` with `json`.
pub fn ports(json: bool) -> Result<(), String> {
    let ports = live::list_serial_ports();
    if json {
        let list: Vec<serde_json::Value> = ports
            .iter()
            .map(
                |(path, description)| serde_json::json!({"path": path, "description": description}),
            )
            .collect();
        let text = serde_json::to_string(&list).map_err(|e| e.to_string())?;
        return write_stdout(&text);
    }
    if ports.is_empty() {
        eprintln!("no serial ports found");
        return Ok(());
    }
    let width = ports.iter().map(|(p, _)| p.len()).max().unwrap_or(0);
    let text: Vec<String> = ports
        .iter()
        .map(|(path, description)| format!("{path:width$}  {description}"))
        .collect();
    write_stdout(&text.join("\n"))
}

/// The pipeline the CLI uses: no calibration applied (the file's magnetometer is raw).
fn pipeline(rate_hz: Option<f64>) -> LivePipeline {
    LivePipeline::new(PipelineOptions {
        assumed_rate_hz: rate_hz,
        apply_live_calibration: false,
        ..PipelineOptions::default()
    })
}

fn format_name(format: Option<FormatKind>) -> &'static str {
    match format {
        Some(FormatKind::MotionCal) => "MotionCal Raw:/Uni:",
        Some(FormatKind::XioCsv) => "x-io CSV",
        Some(FormatKind::GenericCsv) => "CSV",
        Some(FormatKind::MagXyz) => "x,y,z",
        Some(FormatKind::XImu3Ascii) => "x-IMU3 ASCII",
        Some(FormatKind::AdafruitAhrs) => "Adafruit AHRS (orientation only)",
        None => "no format detected",
    }
}

/// `imulab record`.
pub fn record(args: &RecordArgs) -> Result<(), String> {
    if let Some(s) = args.seconds
        && !(s.is_finite() && s > 0.0)
    {
        return Err(format!("--seconds must be a finite value > 0, got {s}"));
    }
    if let Some(n) = args.samples
        && !(1..=MAX_RECORDED_SAMPLES).contains(&n)
    {
        return Err(format!(
            "--samples must be 1-{MAX_RECORDED_SAMPLES}, got {n}"
        ));
    }
    if let Some(r) = args.rate_hz
        && !(r.is_finite() && r > 0.0)
    {
        return Err(format!("--rate-hz must be a finite value > 0, got {r}"));
    }
    let request = SourceRequest::Serial {
        port: args.port.clone(),
        baud: args.baud,
    };
    let mut source = live::open_source(&request)?;
    let mut pipeline = pipeline(args.rate_hz);
    let mut recorder = Recorder::new();
    let start = Instant::now();
    let mut last_bytes = start;
    let mut examples: Vec<(u64, String)> = Vec::new();
    let mut seen_line = 0;
    let outcome = loop {
        let now = start.elapsed().as_secs_f64();
        let bytes = source.poll(now);
        if !bytes.is_empty() {
            last_bytes = Instant::now();
        }
        let new = pipeline.feed(&bytes, now);
        let want = args
            .samples
            .map_or(usize::MAX, |n| n.saturating_sub(recorder.len()));
        recorder.extend(pipeline.newest(new).take(want).map(|s| &s.sample));
        for line in pipeline.console() {
            if line.line_no > seen_line {
                seen_line = line.line_no;
                if examples.len() < UNPARSED_EXAMPLES {
                    examples.push((line.line_no, line.text.clone()));
                }
            }
        }
        if args.samples.is_some_and(|n| recorder.len() >= n)
            || args.seconds.is_some_and(|s| now >= s)
        {
            break Ok(());
        }
        if recorder.is_full() {
            break Err(format!(
                "the recording is full ({MAX_RECORDED_SAMPLES} samples)"
            ));
        }
        if bytes.is_empty() {
            if let SourceState::Disconnected(reason) = source.state() {
                break Err(reason);
            }
            if last_bytes.elapsed().as_secs_f64() > NO_DATA_TIMEOUT_SECS {
                break Err(format!(
                    "no data from {} for {NO_DATA_TIMEOUT_SECS:.0} s (wrong port or baud rate?)",
                    args.port
                ));
            }
            std::thread::sleep(IDLE_POLL);
        }
    };
    let secs = start.elapsed().as_secs_f64();
    source.disconnect("recording finished");
    let bytes = recorder.to_bytes(&source.name(), None);
    std::fs::write(&args.out, &bytes)
        .map_err(|e| format!("cannot write {}: {e}", args.out.display()))?;
    eprintln!(
        "recorded {} samples in {secs:.1} s from {} ({}) to {} ({} bytes)",
        recorder.len(),
        args.port,
        format_name(pipeline.format()),
        args.out.display(),
        bytes.len()
    );
    let unparsed = pipeline.unknown_lines();
    if unparsed > 0 {
        eprintln!("{unparsed} lines could not be parsed, e.g.:");
        for (line_no, text) in &examples {
            eprintln!("  line {line_no}: {text}");
        }
    }
    outcome.map_err(|reason| {
        format!(
            "{reason}; stopped after {} samples (written to {})",
            recorder.len(),
            args.out.display()
        )
    })
}

/// `imulab send-cal`.
pub fn send_cal(args: &SendCalArgs) -> Result<(), String> {
    if !(args.timeout_secs.is_finite() && args.timeout_secs > 0.0) {
        return Err(format!(
            "--timeout must be a finite value > 0, got {}",
            args.timeout_secs
        ));
    }
    let path = &args.calibration;
    let text = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let cal = export::import(ExportFormat::Json, &text)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let field = cal.field_strength.ok_or_else(|| {
        format!(
            "{}: no \"field_strength\" (give the JSON `imulab calibrate --json` prints)",
            path.display()
        )
    })?;
    if cal.units.as_deref() == Some("counts") {
        eprintln!(
            "imulab: warning: {} is in raw counts; the calibration sketches expect µT",
            path.display()
        );
    }
    let h = cal.hard_iron;
    let s = cal.soft_iron;
    let packet = live::packet_from_parts(
        [h.x, h.y, h.z],
        field,
        std::array::from_fn(|i| std::array::from_fn(|j| s.get((i, j)).copied().unwrap_or(0.0))),
    )
    .map_err(|reason| format!("{}: {reason}", path.display()))?;
    let request = SourceRequest::Serial {
        port: args.port.clone(),
        baud: args.baud,
    };
    let mut source = live::open_source(&request)?;
    let mut pipeline = pipeline(None);
    let start = Instant::now();
    let mut send_cal = SendCal::start(
        packet,
        source.as_mut(),
        &pipeline,
        0.0,
        SendCalOptions {
            timeout_secs: args.timeout_secs,
        },
    );
    let result = loop {
        let now = start.elapsed().as_secs_f64();
        let bytes = source.poll(now);
        pipeline.feed(&bytes, now);
        send_cal.step(source.as_mut(), &pipeline, now);
        match send_cal.state() {
            SendCalState::Waiting => {
                if bytes.is_empty() {
                    std::thread::sleep(IDLE_POLL);
                }
            }
            SendCalState::Confirmed => break Ok(()),
            SendCalState::NotConfirmed(reason) => break Err(reason.clone()),
        }
    };
    source.disconnect("send-cal finished");
    let p = send_cal.packet();
    let sends = send_cal.sends();
    let plural = if sends == 1 { "" } else { "s" };
    match result {
        Ok(()) => write_stdout(&format!(
            "confirmed: {} echoed the calibration (hard iron [{}, {}, {}] µT, field {} µT) \
             after {:.2} s, {sends} send{plural}",
            args.port,
            p.mag_hard_iron_ut[0],
            p.mag_hard_iron_ut[1],
            p.mag_hard_iron_ut[2],
            p.field_strength_ut,
            send_cal.elapsed_secs().unwrap_or(0.0),
        )),
        Err(reason) => Err(format!(
            "send-cal to {}: not confirmed: {reason} ({sends} send{plural})",
            args.port
        )),
    }
}

/// Time between two frames of [`journal_record`], as the app's 60 frames a second.
const JOURNAL_FRAME: Duration = Duration::from_micros(16_667);

/// `imulab journal-record` (hidden, the kill test of issue 7): the simulated device at
/// `rate_hz` through a [`live::LiveSession`] recording with the native journal
/// ([`crate::platform::FileJournal`] in [`crate::platform::journal_dir`]) as the app runs it,
/// one [`live::LiveSession::step`] a frame on a wall clock. Each frame prints
/// `frame N wall_secs T recorded N last_secs T journaled N` (the recorder's samples and the
/// time of its last, the samples in the journal), flushed, so the parent sees the state up to
/// the moment it kills the process. After `seconds` it flushes the journal and exits without
/// stopping the recording: the journal stays, as after a crash.
///
/// # Errors
/// No data directory, a journal write that failed, `seconds` not finite and ≥ 0, stdout closed.
pub fn journal_record(seconds: f64, rate_hz: f64) -> Result<(), String> {
    if !(seconds.is_finite() && seconds >= 0.0) {
        return Err(format!(
            "--seconds must be a finite value >= 0, got {seconds}"
        ));
    }
    let dir = crate::platform::journal_dir()
        .ok_or_else(|| "no data directory for the journal: set IMULAB_JOURNAL_DIR".to_owned())?;
    let config = live::SimDeviceConfig {
        rate_hz,
        ..live::SimDeviceConfig::default()
    };
    let mut session = live::LiveSession::connect_sim(&config);
    session.handle(&live::LiveAction::StartRecording);
    session.attach_journal(Box::new(crate::platform::FileJournal::new(dir.clone())));
    write_stdout(&format!("journal {}", dir.display()))?;
    let start = Instant::now();
    let mut frame: u64 = 0;
    loop {
        let now = start.elapsed().as_secs_f64();
        session.step(now);
        frame += 1;
        let (recorded, last_secs) = session.recorder().map_or((0, f64::NAN), |r| {
            (
                r.len(),
                r.samples().last().map_or(f64::NAN, |s| s.time_secs),
            )
        });
        let journaled = session.journal().map_or(0, live::journal::Journal::written);
        write_stdout(&format!(
            "frame {frame} wall_secs {now:.4} recorded {recorded} last_secs {last_secs:.4} \
             journaled {journaled}"
        ))?;
        if let Some(e) = session.journal().and_then(live::journal::Journal::error) {
            return Err(format!("journal: {e}"));
        }
        if now >= seconds {
            break;
        }
        std::thread::sleep(JOURNAL_FRAME);
    }
    session.flush_journal();
    Ok(())
}
