//! `imulab fuse`: run a filter of the family over a recording and write the orientation of
//! every sample as CSV `Time (s),W,X,Y,Z` (Hamilton quaternion `earth_from_body`, scalar first,
//! in the chosen earth frame, NED by default); `imulab fuse --list` describes the filters.
//!
//! The recording (any supported format, optionally gzip-compressed) is streamed
//! ([`FileStream`]): read a megabyte at a time, each sample filtered and its
//! row written as it is parsed ([`imulab_core::filter::StreamingRun`], the same orientations
//! as [`imulab_core::filter::run_filter_remapped`] over the whole file), so memory stays
//! bounded whatever the length; the reading and parsing run on a second thread, a few
//! megabytes ahead of the filter. `--offline` needs every sample for its backward pass and keeps
//! them compactly ([`imulab_core::filter::CompactRecording`]: readings in `f32`, 61 bytes a
//! sample with the result). One output row per input sample. A filter that needs a sensor the
//! recording lacks is an error, found before anything is written; a 9D-capable filter on a
//! recording without magnetometer runs 6D with a warning.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use imulab_core::calibration::imu::ImuCorrection;
use imulab_core::calibration::imu::export as imu_export;
use imulab_core::filter::{
    self, DEFAULT_FILTER, EarthFrame, FILTERS, FilterError, FilterSpec, SensorRemap,
};
use imulab_core::formats::write::{
    ORIENTATION_HEADER, push_orientation_row, write_orientation_csv,
};
use imulab_core::formats::{ImuSample, Recording, Sensors};
use imulab_core::geomag;
use nalgebra::UnitQuaternion;

use super::common::{model_field, note_read_warnings, write_stdout};
use super::stream::FileStream;

/// `imulab fuse`'s arguments.
#[expect(
    clippy::doc_markdown,
    reason = "the field docs are clap's --help text: plain words, not Markdown"
)]
#[derive(Clone, Debug, clap::Args, Default, PartialEq)]
pub struct FuseArgs {
    /// The recording (any supported format, optionally gzip-compressed).
    pub file: Option<PathBuf>,
    /// The filter (see --list; default: the best filter).
    #[arg(long, value_name = "NAME")]
    pub filter: Option<String>,
    /// List the filters: names, labels, the sensors they need, parameters with units and
    /// defaults.
    #[arg(long)]
    pub list: bool,
    /// Earth frame of the output: ned (x north, y east, z down), enu (x east, y north,
    /// z up) or nwu (x north, y west, z up).
    #[arg(long, default_value = "ned", value_name = "ned|enu|nwu")]
    pub frame: String,
    /// Do not use the magnetometer (6D: the heading is free and drifts).
    #[arg(long)]
    pub no_mag: bool,
    /// Offline mode: forward-backward smoothing over the whole recording.
    #[arg(long)]
    pub offline: bool,
    /// Turn the heading from magnetic to true north: the declination in degrees (east
    /// positive), or `auto` for the World Magnetic Model's at --location and --date.
    #[arg(long, value_name = "DEG|auto", allow_hyphen_values = true)]
    pub declination: Option<String>,
    /// Where the recording was made, for --declination auto: LAT,LON or LAT,LON,ALT_M.
    #[arg(long, value_name = "LAT,LON[,ALT_M]", allow_hyphen_values = true)]
    pub location: Option<String>,
    /// When the recording was made, for --declination auto (default: today, UTC).
    #[arg(long, value_name = "YYYY-MM-DD")]
    pub date: Option<String>,
    /// Apply an IMU calibration to the gyroscope and accelerometer before fusion: the JSON
    /// of imulab calibrate-imu --json (or --export json).
    #[arg(long, value_name = "CAL.json")]
    pub imu_cal: Option<PathBuf>,
    /// Output CSV file (default or `-`: standard output; gzip if it ends in .gz).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// The IMU calibration of `--imu-cal`, read from `imulab calibrate-imu`'s JSON.
fn imu_correction(path: &Path) -> Result<ImuCorrection, String> {
    let text =
        std::fs::read_to_string(path).map_err(|e| format!("--imu-cal {}: {e}", path.display()))?;
    imu_export::parse_json(&text).map_err(|e| format!("--imu-cal {}: {e}", path.display()))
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

/// Output bytes gathered before they are written.
const OUT_CHUNK_BYTES: usize = 1 << 20;

/// Samples held at most while waiting for every sensor the recording names to show (about
/// 27 MB): a filter's sensors must be known before its first row. Past it (a sensor column
/// that stays empty, a protocol without magnetometer messages) the rest of the file is read
/// once to learn them, then the file is streamed from the start.
const LOOKAHEAD_SAMPLES: usize = 1 << 18;

/// Where the CSV goes: standard output, a file, or a gzip-compressed file.
enum Sink {
    Stdout(std::io::StdoutLock<'static>),
    File(std::fs::File),
    Gzip(flate2::write::GzEncoder<std::io::BufWriter<std::fs::File>>),
}

/// The CSV being written, a megabyte at a time: header first, then a row per sample.
struct CsvOut {
    sink: Sink,
    buf: Vec<u8>,
    /// Standard output was closed by the reader (`imulab fuse f | head`): the rest is
    /// dropped, not an error.
    closed: bool,
    path: Option<PathBuf>,
}

impl CsvOut {
    /// Open `out` (`None` or `-`: standard output; a `.gz` name: gzip-compressed).
    fn create(out: Option<&Path>) -> Result<Self, String> {
        let path = out.filter(|p| p.as_os_str() != "-");
        let sink = match path {
            None => Sink::Stdout(std::io::stdout().lock()),
            Some(path) => {
                let file = std::fs::File::create(path)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                if path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
                {
                    Sink::Gzip(flate2::write::GzEncoder::new(
                        std::io::BufWriter::with_capacity(1 << 20, file),
                        flate2::Compression::default(),
                    ))
                } else {
                    // Megabyte chunks: no BufWriter needed.
                    Sink::File(file)
                }
            }
        };
        let mut buf = Vec::with_capacity(OUT_CHUNK_BYTES + 256);
        buf.extend_from_slice(ORIENTATION_HEADER.as_bytes());
        buf.push(b'\n');
        Ok(Self {
            sink,
            buf,
            closed: false,
            path: path.map(Path::to_path_buf),
        })
    }

    fn error(&self, e: &std::io::Error) -> String {
        match &self.path {
            None => format!("cannot write to stdout: {e}"),
            Some(p) => format!("cannot write {}: {e}", p.display()),
        }
    }

    #[inline]
    fn row(&mut self, time_secs: f64, q: &UnitQuaternion<f64>) -> Result<(), String> {
        push_orientation_row(&mut self.buf, time_secs, q);
        if self.buf.len() >= OUT_CHUNK_BYTES {
            self.flush_buf()?;
        }
        Ok(())
    }

    fn flush_buf(&mut self) -> Result<(), String> {
        if self.closed {
            self.buf.clear();
            return Ok(());
        }
        let result = match &mut self.sink {
            Sink::Stdout(w) => w.write_all(&self.buf),
            Sink::File(w) => w.write_all(&self.buf),
            Sink::Gzip(w) => w.write_all(&self.buf),
        };
        self.buf.clear();
        match result {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe && self.path.is_none() => {
                self.closed = true;
                Ok(())
            }
            Err(e) => Err(self.error(&e)),
            Ok(()) => Ok(()),
        }
    }

    fn finish(mut self) -> Result<(), String> {
        self.flush_buf()?;
        let result = match self.sink {
            Sink::Stdout(mut w) if !self.closed => w.flush(),
            Sink::Stdout(_) => Ok(()),
            Sink::File(mut w) => w.flush(),
            Sink::Gzip(w) => w.finish().and_then(|mut w| w.flush()),
        };
        match result {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe && self.path.is_none() => Ok(()),
            Err(e) => Err(match &self.path {
                None => format!("cannot write to stdout: {e}"),
                Some(p) => format!("cannot write {}: {e}", p.display()),
            }),
            Ok(()) => Ok(()),
        }
    }
}

/// With `IMULAB_FUSE_TIMINGS` set, the stage times go to stderr (for
/// `benches/fusion/fuse_vs_python.sh`). The file is read on a thread of its own while the
/// samples are filtered (see [`Source::for_each_chunk`]): "read" is then the time the filter
/// waited for parsed samples, not the time spent reading.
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

    /// The time since the last lap goes to `stage` (added up: streaming interleaves them).
    fn lap(&mut self, stage: &'static str) {
        if self.on {
            let now = Instant::now();
            let secs = now.duration_since(self.last).as_secs_f64();
            match self.stages.iter_mut().find(|(k, _)| *k == stage) {
                Some((_, total)) => *total += secs,
                None => self.stages.push((stage, secs)),
            }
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

/// How reading up to the first row ended.
enum Lookahead {
    /// The sensors are known; the rest of the file is still to read.
    Settled(Sensors, FileStream),
    /// The whole file was read: its recording (holding the samples not taken).
    Ended(Box<Recording>),
    /// Too many samples without knowing the sensors.
    TooLong(FileStream),
}

/// Read `stream` until its sensors are settled, keeping the samples in `pending`.
fn look_ahead(
    mut stream: FileStream,
    pending: &mut Vec<ImuSample>,
    file: &Path,
) -> Result<Lookahead, String> {
    loop {
        pending.extend(stream.next_samples()?);
        if let Some(sensors) = stream.settled_sensors() {
            return Ok(Lookahead::Settled(sensors, stream));
        }
        if stream.at_end() {
            let (recording, _) = stream
                .finish()
                .map_err(|e| format!("{}: {e}", file.display()))?;
            return Ok(Lookahead::Ended(Box::new(recording)));
        }
        if pending.len() > LOOKAHEAD_SAMPLES {
            return Ok(Lookahead::TooLong(stream));
        }
    }
}

/// The same path (after resolving links), so that writing `out` would destroy the input
/// before it is read.
fn same_file(input: &Path, out: Option<&Path>) -> bool {
    let Some(out) = out.filter(|p| p.as_os_str() != "-") else {
        return false;
    };
    match (std::fs::canonicalize(input), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The declination `--declination` asks for, radians east (`None`: headings stay magnetic),
/// with how it was found, for the summary.
fn declination(args: &FuseArgs) -> Result<Option<(f64, String)>, String> {
    let Some(value) = args.declination.as_deref() else {
        if args.location.is_some() || args.date.is_some() {
            return Err("--location and --date are for --declination auto".to_owned());
        }
        return Ok(None);
    };
    if value.trim().eq_ignore_ascii_case("auto") {
        let Some(text) = args.location.as_deref() else {
            return Err("--declination auto needs --location LAT,LON[,ALT_M]".to_owned());
        };
        let location = geomag::parse_location(text).map_err(|e| format!("--location: {e}"))?;
        let (field, date) = model_field(&location, args.date.as_deref())?;
        let d = field.declination_rad();
        let how = format!(
            "{:+.2}° ± {:.2}° from {} at {text} on {date}",
            d.to_degrees(),
            field.uncertainty.declination_rad.to_degrees(),
            geomag::MODEL_NAME
        );
        return Ok(Some((d, how)));
    }
    if args.location.is_some() || args.date.is_some() {
        return Err("--location and --date are for --declination auto, not a number".to_owned());
    }
    let deg = value
        .trim()
        .parse::<f64>()
        .ok()
        .filter(|d| d.is_finite() && d.abs() <= 180.0)
        .ok_or_else(|| format!("--declination {value:?}: give degrees (−180 to 180) or auto"))?;
    Ok(Some((deg.to_radians(), format!("{deg:+.2}° as given"))))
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
    let declination = declination(args)?;
    let imu_cal = args.imu_cal.as_deref().map(imu_correction).transpose()?;
    // Every sample as the filter gets it: calibrated when a calibration is given.
    let calibrated = |s: &ImuSample| imu_cal.as_ref().map_or(*s, |c| c.apply(s));
    if same_file(file, args.out.as_deref()) {
        return Err(format!(
            "{}: --out is the recording itself; write the orientations to another file",
            file.display()
        ));
    }
    let mut clock = StageClock::new();
    // The summary of the file (with its per-sensor statistics) is `imulab info`'s: here only
    // the samples and the warnings are used.
    let stream = FileStream::open(file)?.without_statistics();
    let mut pending = Vec::new();
    let (sensors, stream, ended) = match look_ahead(stream, &mut pending, file)? {
        Lookahead::Settled(sensors, stream) => (sensors, Some(stream), None),
        Lookahead::Ended(recording) => (recording.sensors, None, Some(*recording)),
        Lookahead::TooLong(mut stream) => {
            // Learn the sensors from the whole file, then stream it again from the start.
            pending = Vec::new();
            while !stream.at_end() {
                stream.next_samples()?;
            }
            let (recording, _) = stream
                .finish()
                .map_err(|e| format!("{}: {e}", file.display()))?;
            let stream = FileStream::open(file)?.without_statistics();
            (recording.sensors, Some(stream), None)
        }
    };
    if pending.is_empty() && ended.as_ref().is_some_and(|r| r.samples.is_empty()) {
        return Err(format!("{}: no samples", file.display()));
    }
    check_sensors(spec, sensors, args.no_mag).map_err(|e| format!("{}: {e}", file.display()))?;
    clock.lap("read");
    let use_mag = !args.no_mag && sensors.mag;
    let heads_north = spec.needs.mag_required || (spec.needs.mag_optional && use_mag);
    if declination.is_some() && !heads_north {
        return Err(format!(
            "--declination turns a magnetic heading to true north, but `{}` runs without the \
             magnetometer here: its heading points nowhere in particular",
            spec.name
        ));
    }
    // Magnetic NED to true NED, then into the chosen frame (`EarthFrame::from_ned`, with the
    // frame's rotation built once instead of from its matrix for every row).
    let true_from_magnetic = geomag::true_from_magnetic(declination.as_ref().map_or(0.0, |d| d.0));
    let frame_from_ned = frame.frame_from_ned();
    let to_output =
        |ned_from_body: UnitQuaternion<f64>| frame_from_ned * (true_from_magnetic * ned_from_body);
    if spec.needs.mag_optional && !args.no_mag && !sensors.mag {
        eprintln!(
            "imulab: warning: {} has no magnetometer: `{}` runs 6D (heading drifts)",
            file.display(),
            spec.name
        );
    }
    let mut source = Source {
        stream,
        pending,
        ended,
        file,
    };
    let (count, stats, recording) = if args.offline {
        // Forward-backward over the whole recording (NED), then into the chosen frame: every
        // sample is needed for the backward pass, held compactly (61 bytes a sample with the
        // result, see `filter::compact`).
        let mut samples = filter::CompactRecording::new();
        let recording = source.for_each_chunk(|chunk| {
            for s in chunk {
                samples.push(&calibrated(s));
            }
            Ok(())
        })?;
        clock.lap("read");
        let n = filter::SampleSource::len(&samples);
        let mut ned = filter::CompactOrientations::new(n);
        filter::offline::smooth_into(spec.name, use_mag, &samples, &[], &mut ned)
            .map_err(|e| e.to_string())?;
        clock.lap("filter");
        let mut out = CsvOut::create(args.out.as_deref())?;
        for k in 0..n {
            let Some(t) = samples.time_secs(k) else { break };
            out.row(
                t,
                &to_output(filter::OrientationStore::orientation(&ned, k)),
            )?;
        }
        out.finish()?;
        clock.lap("write");
        (n, filter::FilterStats::default(), recording)
    } else {
        let mut f = filter::build_filter(spec.name, use_mag).map_err(|e| e.to_string())?;
        let mut run = filter::StreamingRun::new(&SensorRemap::IDENTITY, EarthFrame::Ned);
        let mut out = CsvOut::create(args.out.as_deref())?;
        let mut count = 0usize;
        let recording = source.for_each_chunk(|chunk| {
            clock.lap("read");
            for s in chunk {
                let q = run.update(&mut *f, &calibrated(s));
                out.row(s.time_secs, &to_output(q))?;
            }
            count += chunk.len();
            clock.lap("filter");
            Ok(())
        })?;
        out.finish()?;
        clock.lap("write");
        (count, f.stats(), recording)
    };
    let mode = if heads_north {
        "magnetometer used"
    } else {
        "no magnetometer"
    };
    let north = match &declination {
        Some((_, how)) => format!("true north (declination {how})"),
        None if heads_north => "magnetic north".to_owned(),
        None => "no north (6D)".to_owned(),
    };
    let summary = format!(
        "fused {} samples with {}{} ({mode}), earth frame {}, heading from {north}; skipped: {} non-finite gyro, {} bad \
         time steps; ignored: {} accelerometer, {} magnetometer readings",
        count,
        spec.name,
        if args.offline { " offline" } else { "" },
        frame.name().to_uppercase(),
        stats.skipped_non_finite,
        stats.skipped_bad_dt,
        stats.rejected_accel,
        stats.rejected_mag
    );
    eprintln!("{summary}");
    if let Some(path) = &args.imu_cal {
        eprintln!(
            "gyroscope and accelerometer calibrated with {} before fusion",
            path.display()
        );
    }
    note_read_warnings(file, &recording);
    clock.report();
    Ok(())
}

/// The samples of the recording in file order: those read ahead, then the rest of the stream,
/// then those the parser held to the end.
struct Source<'a> {
    stream: Option<FileStream>,
    pending: Vec<ImuSample>,
    ended: Option<Recording>,
    file: &'a Path,
}

impl Source<'_> {
    /// Hand every sample to `each`, a chunk at a time; the finished recording (for its
    /// warnings).
    ///
    /// The rest of the file is read and parsed on a second thread while this one runs `each`
    /// (filters and writes): the two halves of the work overlap, each on a core of its own
    /// when two are free. The chunks come in file order through a channel of
    /// [`CHUNKS_AHEAD`], so memory stays bounded; an error stops the stream where it happened,
    /// as reading on this thread would, and an error of `each` stops the reader.
    fn for_each_chunk(
        &mut self,
        mut each: impl FnMut(&[ImuSample]) -> Result<(), String>,
    ) -> Result<Recording, String> {
        each(&std::mem::take(&mut self.pending))?;
        if let Some(stream) = self.stream.take()
            && self.ended.is_none()
        {
            let file = self.file;
            let recording = std::thread::scope(|scope| {
                let (chunks, received) = std::sync::mpsc::sync_channel(CHUNKS_AHEAD);
                let reader = scope.spawn(move || read_ahead(stream, &chunks, file));
                // Ends when the reader is done (its sender dropped), at the end or an error.
                for samples in &received {
                    each(&samples?)?;
                }
                reader
                    .join()
                    .map_err(|_| format!("{}: the reading thread failed", file.display()))?
            })?;
            self.ended = Some(recording);
        }
        let mut recording = self
            .ended
            .take()
            .ok_or_else(|| format!("{}: the recording ended twice", self.file.display()))?;
        each(&std::mem::take(&mut recording.samples))?;
        Ok(recording)
    }
}

/// Parsed chunks (about a megabyte of the file each) waiting for the filter at most: the
/// reading thread waits beyond that.
const CHUNKS_AHEAD: usize = 2;

/// The reading thread of [`Source::for_each_chunk`]: every chunk of `stream` into `chunks`,
/// then the finished recording. A read error is sent (the filter stops there) and ends the
/// reading; so does a filter that stopped listening (its own error is the one reported).
fn read_ahead(
    mut stream: FileStream,
    chunks: &std::sync::mpsc::SyncSender<Result<Vec<ImuSample>, String>>,
    file: &Path,
) -> Result<Recording, String> {
    while !stream.at_end() {
        let samples = stream.next_samples();
        let failed = samples.is_err();
        if chunks.send(samples).is_err() || failed {
            return Err(format!("{}: reading stopped", file.display()));
        }
    }
    let (recording, _) = stream
        .finish()
        .map_err(|e| format!("{}: {e}", file.display()))?;
    Ok(recording)
}
