//! `imulab record`: a serial device recorded to an x-io CSV file, through the same
//! [`LivePipeline`](crate::live::LivePipeline) and [`Recorder`] as the GUI, driven by a
//! `std::time` clock (polling every few milliseconds; the port is read on its own thread).
//!
//! Exits 0 on success, 1 with a one-line cause otherwise; in particular 1 when the device goes
//! away (or stays silent for [`NO_DATA_TIMEOUT_SECS`]) before the requested length, after
//! writing what arrived: the file is usable, but it is not what was asked for.

// Bytes from a device reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::path::PathBuf;
use std::time::Instant;

use super::common::{IDLE_POLL, serial_pipeline};
use crate::live::{self, MAX_RECORDED_SAMPLES, Recorder, SourceRequest, SourceState};

/// `record` gives up when no byte arrived for this long, seconds.
pub const NO_DATA_TIMEOUT_SECS: f64 = 10.0;

/// Lines not understood that `record` quotes on stderr.
const UNPARSED_EXAMPLES: usize = 3;

/// `imulab record`'s arguments.
#[expect(
    clippy::doc_markdown,
    reason = "the field docs are clap's --help text: plain words, not Markdown"
)]
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct RecordArgs {
    /// The serial port: /dev/ttyACM0, /dev/cu.usbmodem1234, COM3 (see imulab ports).
    #[arg(long)]
    pub port: String,
    /// Baud rate, bits per second.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Stop after this many seconds.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Stop after this many samples.
    #[arg(long)]
    pub samples: Option<usize>,
    /// Sample rate of lines without timestamps (MotionCal Raw:), Hz (default: measured from
    /// their arrival).
    #[arg(long)]
    pub rate_hz: Option<f64>,
    /// The x-io CSV file to write.
    #[arg(long)]
    pub out: PathBuf,
}

/// `imulab record`.
pub fn run(args: &RecordArgs) -> Result<(), String> {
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
    let mut pipeline = serial_pipeline(args.rate_hz);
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
            if line.line_no > seen_line && line.used.is_none() {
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
    let file_name = crate::platform::file_name(&args.out);
    let sidecar = recorder.sidecar(&file_name, &source.name(), None, &pipeline);
    let files = crate::saved_session::CsvWithSidecar {
        file_name,
        csv: recorder.to_bytes(),
        sidecar,
    };
    let bytes = files.csv.len();
    if let crate::loader::Outcome::Failed { message, .. } =
        crate::platform::write_with_sidecar(&args.out, &files)
    {
        return Err(format!("cannot write {message}"));
    }
    eprintln!(
        "recorded {} samples in {secs:.1} s from {} ({}) to {} ({bytes} bytes; source and \
         calibration in {})",
        recorder.len(),
        args.port,
        live::format_label(pipeline.format()),
        args.out.display(),
        crate::saved_session::sidecar_name(&files.file_name),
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
