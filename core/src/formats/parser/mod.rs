//! The line-level parser: detects the format from the first meaningful lines, then turns each
//! line into a sample. It sees whole lines (without the line ending) in order, so its output
//! does not depend on how the bytes were chunked.

use memchr::memmem;

use super::header::{Sensor, Target};
use super::number::parse_field;
use super::units::{UnitNote, UnitSource, UnitsReport};
use super::warnings::{Kind, Warnings, snippet};
use super::{DeviceOrientation, FormatKind, ImuSample, ParseError, ParseOptions, Sensors};

mod csv;
mod motioncal;
mod ximu3;
mod xyz;

pub(crate) use ximu3::XImu3State;

/// Lines of non-data text tolerated before the format must be known.
const MAX_DETECT_LINES: u64 = 1000;
/// Rows buffered (in source units) while waiting to infer units from their magnitudes.
const INFER_ROWS: usize = 4096;

/// Slot of a value in a row: 0 time, 1..4 gyro, 4..7 accel, 7..10 mag.
const IGNORE: u8 = u8::MAX;

fn slot_of(target: Target) -> u8 {
    match target {
        Target::Time => 0,
        Target::Axis(Sensor::Gyro, a) => 1 + a,
        Target::Axis(Sensor::Accel, a) => 4 + a,
        Target::Axis(Sensor::Mag, a) => 7 + a,
        Target::Ignore => IGNORE,
    }
}

/// Field delimiter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Delim {
    Byte(u8),
    Whitespace,
}

/// The most frequent of comma, semicolon and tab (whitespace when there is none); a tie goes
/// to the comma, then the semicolon.
fn detect_delim(line: &[u8]) -> Delim {
    let count = |b: u8| memchr::memchr_iter(b, line).count();
    let (c, s, t) = (count(b','), count(b';'), count(b'\t'));
    if c == 0 && s == 0 && t == 0 {
        Delim::Whitespace
    } else if s > c && s >= t {
        Delim::Byte(b';')
    } else if t > c && t > s {
        Delim::Byte(b'\t')
    } else {
        Delim::Byte(b',')
    }
}

/// Split a line into fields (slow path, used for headers and odd rows).
fn split_fields(line: &[u8], delim: Delim) -> Vec<&[u8]> {
    match delim {
        Delim::Byte(b) => line.split(move |&x| x == b).collect(),
        Delim::Whitespace => line
            .split(|x| *x == b' ' || *x == b'\t')
            .filter(|f| !f.is_empty())
            .collect(),
    }
}

fn trim(field: &[u8]) -> &[u8] {
    let field = field.trim_ascii();
    let field = field.strip_prefix(b"\"").unwrap_or(field);
    let field = field.strip_suffix(b"\"").unwrap_or(field);
    field.trim_ascii()
}

/// Parse a field on the slow path: trimmed, quotes removed, decimal comma accepted when the
/// delimiter is not a comma.
fn parse_slow(field: &[u8], delim: Delim) -> Option<f64> {
    let f = trim(field);
    if f.is_empty() {
        return None;
    }
    if let Some(v) = parse_field(f) {
        return Some(v);
    }
    if delim != Delim::Byte(b',') && memchr::memchr(b',', f).is_some() {
        let fixed: Vec<u8> = f
            .iter()
            .map(|&b| if b == b',' { b'.' } else { b })
            .collect();
        return parse_field(&fixed);
    }
    None
}

fn looks_binary(line: &[u8]) -> bool {
    let control = line
        .iter()
        .filter(|&&b| b == 0 || (b < 0x20 && b != b'\t') || b == 0x7f)
        .count();
    if control > 0 && (control * 20 > line.len() || memchr::memchr(0, line).is_some()) {
        return true;
    }
    // Mostly bytes ≥ 0x80 that are not UTF-8: binary (a Latin-1 header with a `°` or `µ` has
    // a few such bytes among ASCII and is still text).
    let high = line.iter().filter(|&&b| b >= 0x80).count();
    high * 4 > line.len() && std::str::from_utf8(line).is_err()
}

/// UTF-16 text without a byte-order mark: ASCII characters with a NUL byte between each two
/// (the line split at the `0A` byte leaves a NUL at one end).
fn looks_utf16(line: &[u8]) -> bool {
    let line = line.strip_prefix(b"\0").unwrap_or(line);
    let line = line.strip_suffix(b"\0").unwrap_or(line);
    if line.len() < 7 {
        return false;
    }
    let printable = |b: u8| b == b'\t' || b == b'\r' || (0x20..0x7f).contains(&b);
    line.iter()
        .enumerate()
        .all(|(i, &b)| if i % 2 == 0 { printable(b) } else { b == 0 })
}

/// Units decided for a CSV (or fixed by a protocol): the factors to SI.
#[derive(Clone, Copy, Debug)]
struct Scales {
    time: f64,
    gyro: f64,
    accel: f64,
    mag: f64,
}

/// Per-sensor unit state of a CSV while parsing.
#[derive(Clone, Debug, Default)]
struct PendingUnits {
    time: Option<UnitNote>,
    gyro: Option<UnitNote>,
    accel: Option<UnitNote>,
    mag: Option<UnitNote>,
}

#[derive(Debug)]
struct CsvState {
    delim: Delim,
    /// Value slot per column.
    slots: Vec<u8>,
    names: Vec<String>,
    header_fields: usize,
    has_time: bool,
    sensors: Sensors,
    units: PendingUnits,
    scales: Option<Scales>,
    /// Rows in source units waiting for unit inference.
    raw: Vec<ImuSample>,
    /// Time of the last raw (unscaled) row, for order checks before the scale is known.
    last_raw_time: Option<f64>,
    rows: u64,
}

#[derive(Debug)]
struct XyzState {
    delim: Delim,
    index: u64,
}

#[derive(Debug, Default)]
struct MotionCalState {
    /// The last `Raw:` sample, held back one line in case its `Uni:` twin follows.
    pending: Option<ImuSample>,
    index: u64,
    raw_lines: u64,
    uni_lines: u64,
    paired: u64,
    other_lines: u64,
    first_other: Option<(u64, String)>,
    /// Adafruit `Orientation:` / `Quaternion:` lines read.
    orientation_lines: u64,
    /// A `Quaternion:` line has been seen: `Orientation:` lines (the same filter state, rounded
    /// to 2 decimals) are then read but not emitted.
    quaternion_seen: bool,
    /// Orientations emitted (their clock when there are no sensor lines).
    orientation_index: u64,
    /// Whether the `Raw:` lines are calibrated SI values (decided at the first one, see
    /// `motioncal::raw_line_is_si`); `None` before it.
    raw_si: Option<bool>,
}

#[derive(Debug)]
enum Mode {
    Detecting,
    Csv(Box<CsvState>),
    MagXyz(XyzState),
    MotionCal(MotionCalState),
    XImu3(Box<XImu3State>),
    Failed(ParseError),
}

/// The line parser. Fed whole lines by the byte-level [`super::StreamParser`].
#[derive(Debug)]
pub(crate) struct LineParser {
    options: ParseOptions,
    mode: Mode,
    format: Option<FormatKind>,
    pub(crate) line_no: u64,
    pub(crate) warnings: Warnings,
    /// Samples ready for the caller, in SI.
    pub(crate) out: Vec<ImuSample>,
    /// Orientations the device reported itself, ready for the caller.
    pub(crate) orientations: Vec<DeviceOrientation>,
    /// Lines used as data or as a header (the rest are text the caller may show).
    pub(crate) understood: u64,
    units: UnitsReport,
    sensors: Sensors,
    skipped_text: u64,
    first_skipped: Option<(u64, String)>,
    binary_lines: u64,
    nonblank_lines: u64,
    /// Samples already handed out by [`LineParser::take`].
    taken: u64,
    /// Live: rows of three numbers held while it is not yet clear that the stream is an
    /// `x,y,z` dump ([`super::LIVE_XYZ_ROWS`]).
    xyz_candidates: Vec<Vec<u8>>,
    /// Whether the samples handed out still count in the analysis ([`Self::running`]).
    pub(crate) analyse_taken: bool,
    /// The analysis of the samples handed out, when [`Self::analyse_taken`].
    running: super::analysis::Running,
}

/// Everything the parser produced, for assembling a [`super::Recording`].
pub(crate) struct Parsed {
    pub format: FormatKind,
    pub samples: Vec<ImuSample>,
    pub orientations: Vec<DeviceOrientation>,
    pub sensors: Sensors,
    pub units: UnitsReport,
    pub warnings: Warnings,
    pub timestamps: bool,
    pub assumed_rate_hz: f64,
    /// The analysis of the samples taken so far (empty unless they are analysed).
    pub running: super::analysis::Running,
}

impl LineParser {
    pub(crate) fn new(options: ParseOptions) -> Self {
        let cap = options.max_warnings_per_kind;
        Self {
            options,
            mode: Mode::Detecting,
            format: None,
            line_no: 0,
            warnings: Warnings::new(cap),
            out: Vec::new(),
            orientations: Vec::new(),
            understood: 0,
            units: UnitsReport::default(),
            sensors: Sensors::default(),
            skipped_text: 0,
            first_skipped: None,
            binary_lines: 0,
            nonblank_lines: 0,
            taken: 0,
            xyz_candidates: Vec::new(),
            analyse_taken: false,
            running: super::analysis::Running::default(),
        }
    }

    /// Move out the samples ready so far (live streams).
    /// See [`super::StreamParser::skip_statistics`].
    pub(crate) fn skip_statistics(&mut self) {
        self.running.skip_statistics();
    }

    pub(crate) fn take(&mut self) -> Vec<ImuSample> {
        self.taken += self.out.len() as u64;
        if self.analyse_taken {
            for s in &self.out {
                self.running.add(s);
            }
        }
        std::mem::take(&mut self.out)
    }

    /// Move out the device orientations ready so far (live streams).
    pub(crate) fn take_orientations(&mut self) -> Vec<DeviceOrientation> {
        std::mem::take(&mut self.orientations)
    }

    /// The format, once detected.
    pub(crate) fn format(&self) -> Option<FormatKind> {
        self.format
    }

    /// See [`super::StreamParser::raw_lines_are_si`].
    pub(crate) fn raw_lines_are_si(&self) -> bool {
        matches!(&self.mode, Mode::MotionCal(state) if state.raw_si == Some(true))
    }

    /// See [`super::StreamParser::has_timestamps`].
    pub(crate) fn has_timestamps(&self) -> Option<bool> {
        match &self.mode {
            Mode::Csv(state) => Some(state.has_time),
            Mode::MotionCal(_) | Mode::MagXyz(_) => Some(false),
            Mode::XImu3(_) => Some(true),
            Mode::Detecting | Mode::Failed(_) => None,
        }
    }

    /// The error detection gave up with, if it has.
    pub(crate) fn failure(&self) -> Option<&ParseError> {
        match &self.mode {
            Mode::Failed(e) => Some(e),
            _ => None,
        }
    }

    /// Whether detection has given up (the parser ignores all further lines).
    pub(crate) fn failed(&self) -> bool {
        matches!(self.mode, Mode::Failed(_))
    }

    /// A line was longer than the cap: it is dropped and reported.
    pub(crate) fn overlong_line(&mut self, len: u64, cap: usize) {
        self.line_no += 1;
        let line = self.line_no;
        self.warnings.push_with(Kind::LongLine, || {
            format!("line {line}: {len} bytes, longer than the {cap}-byte line limit; skipped")
        });
        if matches!(self.mode, Mode::Detecting) {
            self.binary_lines += 1;
            self.count_detect_line();
        }
    }

    /// The line now arriving (`line_no + 1`) has gone past the line cap; `head` is its start.
    /// Before the format is known there is no point reading on: detection fails here, as binary
    /// data when the start looks binary, else as a line too long (the byte-level parser then
    /// drops the rest of the input cheaply, and a file reader may stop).
    pub(crate) fn overlong_started(&mut self, head: &[u8], cap: usize) {
        if !matches!(self.mode, Mode::Detecting) {
            return;
        }
        let line = self.line_no + 1;
        self.mode = Mode::Failed(if looks_utf16(head) {
            ParseError::Utf16 {
                encoding: "no byte-order mark, NUL bytes between ASCII characters",
            }
        } else if looks_binary(head) {
            ParseError::Binary { line }
        } else {
            ParseError::LineTooLong {
                line,
                limit_bytes: cap,
            }
        });
    }

    /// One line without its line ending (a trailing `\r` is removed here). `last` is true for a
    /// final line that had no newline.
    pub(crate) fn line(&mut self, mut line: &[u8], truncated: bool) {
        self.line_no += 1;
        // UTF-16 with a byte-order mark never gets here: the byte-level parser transcodes it.
        if let Some(rest) = line.strip_suffix(b"\r") {
            line = rest;
        }
        if self.line_no == 1
            && let Some(rest) = line.strip_prefix(b"\xEF\xBB\xBF")
        {
            line = rest;
        }
        match &mut self.mode {
            Mode::Csv(_) => self.csv_row(line, truncated),
            Mode::MotionCal(_) => self.motioncal_line(line, truncated),
            Mode::MagXyz(_) => self.xyz_line(line, truncated),
            Mode::XImu3(_) => self.ximu3_line(line, truncated),
            Mode::Detecting => self.detect(line, truncated),
            Mode::Failed(_) => {}
        }
    }

    fn count_detect_line(&mut self) {
        if self.nonblank_lines >= MAX_DETECT_LINES && matches!(self.mode, Mode::Detecting) {
            let reason = if self.binary_lines * 2 > self.nonblank_lines {
                ParseError::Binary {
                    line: self.first_skipped.as_ref().map_or(1, |f| f.0),
                }
            } else {
                ParseError::UnknownFormat {
                    line: self.line_no,
                    reason: format!(
                        "no header, data row, Raw:/Uni:/Orientation:/Quaternion: line or \
                         x-IMU3 message in the first {MAX_DETECT_LINES} lines"
                    ),
                }
            };
            self.mode = Mode::Failed(reason);
        }
    }

    fn detect(&mut self, line: &[u8], truncated: bool) {
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() {
            return;
        }
        self.nonblank_lines += 1;
        // imulab's own notes (`# imulab live recording …`, `# imulab session {…}`) are
        // comments, whatever they contain.
        if trimmed.starts_with(b"# imulab ") {
            self.count_detect_line();
            return;
        }
        if looks_utf16(trimmed) {
            self.mode = Mode::Failed(ParseError::Utf16 {
                encoding: "no byte-order mark, NUL bytes between ASCII characters",
            });
            return;
        }
        if looks_binary(trimmed) {
            self.binary_lines += 1;
            if self.first_skipped.is_none() {
                self.first_skipped = Some((self.line_no, snippet(trimmed, 40)));
            }
            self.skipped_text += 1;
            self.count_detect_line();
            return;
        }
        // MotionCal and Adafruit AHRS serial lines may follow any amount of log text.
        let sensor_tag =
            memmem::find(trimmed, b"Raw:").is_some() || memmem::find(trimmed, b"Uni:").is_some();
        if sensor_tag || motioncal::orientation_tag(trimmed).is_some() {
            self.start_motioncal(if sensor_tag {
                FormatKind::MotionCal
            } else {
                FormatKind::AdafruitAhrs
            });
            self.motioncal_line(trimmed, truncated);
            return;
        }
        // x-IMU3 ASCII data messages: `I,<timestamp us>,…`.
        if ximu3::is_data_message(trimmed) {
            self.start_ximu3();
            self.ximu3_line(trimmed, truncated);
            return;
        }
        let delim = detect_delim(trimmed);
        let fields = split_fields(trimmed, delim);
        let numeric = fields.iter().all(|f| parse_slow(f, delim).is_some());
        if !(numeric && fields.len() == 3) {
            // Not another row of three numbers: those held were not an x,y,z dump.
            self.xyz_candidates.clear();
        }
        if numeric {
            if fields.len() == 3 && self.options.live {
                self.xyz_candidates.push(trimmed.to_vec());
                if self.xyz_candidates.len() < super::LIVE_XYZ_ROWS {
                    self.count_detect_line();
                    return;
                }
                self.start_xyz(delim);
                for row in std::mem::take(&mut self.xyz_candidates) {
                    self.xyz_line(&row, false);
                }
            } else if fields.len() == 3 {
                self.start_xyz(delim);
                self.xyz_line(trimmed, truncated);
            } else if self.options.live && matches!(fields.len(), 9 | 10) {
                self.start_headerless_live_csv(delim, fields.len());
                self.csv_row(trimmed, truncated);
            } else {
                self.mode = Mode::Failed(ParseError::UnknownFormat {
                    line: self.line_no,
                    reason: format!(
                        "a headerless row of {} numbers: without a header only x,y,z \
                         magnetometer dumps (3 columns) are understood",
                        fields.len()
                    ),
                });
            }
            return;
        }
        if self.try_header(trimmed, delim) {
            return;
        }
        // Other `#` lines that are not a header (EuRoC's `#timestamp [ns],…` is one) are a
        // logger's comments: skipped without a warning.
        if trimmed.first() == Some(&b'#') {
            self.count_detect_line();
            return;
        }
        self.skipped_text += 1;
        if self.first_skipped.is_none() {
            self.first_skipped = Some((self.line_no, snippet(trimmed, 60)));
        }
        self.count_detect_line();
    }

    /// A live stream of headerless rows of 9 or 10 numbers: read in x-io's column order with
    /// a header of common names and no units (inferred from the magnitudes); see
    /// [`ParseOptions::live`].
    fn start_headerless_live_csv(&mut self, delim: Delim, fields: usize) {
        const NAMES: [&str; 10] = ["t", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz"];
        let names = NAMES
            .get(NAMES.len().saturating_sub(fields)..)
            .unwrap_or(&NAMES);
        let joint = match delim {
            Delim::Byte(b) => char::from(b).to_string(),
            Delim::Whitespace => " ".to_owned(),
        };
        let header = names.join(&joint);
        let line = self.line_no;
        if self.try_header(header.as_bytes(), delim) {
            // The made-up header is not a line of the stream.
            self.understood = self.understood.saturating_sub(1);
            self.warnings.push(
                Kind::Format,
                format!(
                    "line {line}: rows of {fields} numbers without a header: read in x-io's \
                     column order ({}), units from their magnitudes",
                    names.join(", ")
                ),
            );
        }
    }

    fn note_skipped_text(&mut self) {
        if self.skipped_text > 0 {
            let n = self.skipped_text;
            let first = self.first_skipped.clone();
            self.warnings.push_with(Kind::Format, || match first {
                Some((line, text)) => format!(
                    "{n} line(s) of text before the data were skipped (first: line {line}: \"{text}\")"
                ),
                None => format!("{n} line(s) of text before the data were skipped"),
            });
        }
    }

    /// Flush everything: pending rows, unit decisions; then hand over the result.
    pub(crate) fn finish(mut self) -> Result<Parsed, ParseError> {
        match &self.mode {
            Mode::Detecting => {
                let err = if self.nonblank_lines == 0 {
                    ParseError::Empty
                } else if self.binary_lines * 2 >= self.nonblank_lines {
                    ParseError::Binary {
                        line: self.first_skipped.as_ref().map_or(1, |f| f.0),
                    }
                } else {
                    ParseError::UnknownFormat {
                        line: self.first_skipped.as_ref().map_or(1, |f| f.0),
                        reason: "no header with sensor columns, no x,y,z rows, no Raw:/Uni:/\
                                 Orientation:/Quaternion: lines and no x-IMU3 messages"
                            .into(),
                    }
                };
                return Err(err);
            }
            Mode::Failed(e) => return Err(e.clone()),
            _ => {}
        }
        self.resolve_units();
        if matches!(self.mode, Mode::XImu3(_)) {
            self.finish_ximu3();
        }
        let mut timestamps = true;
        match &mut self.mode {
            Mode::Csv(state) => {
                timestamps = state.has_time;
                self.units.time.clone_from(&state.units.time);
                self.units.gyro.clone_from(&state.units.gyro);
                self.units.accel.clone_from(&state.units.accel);
                self.units.mag.clone_from(&state.units.mag);
                if !state.has_time {
                    let rate = self.options.assumed_rate_or_default_hz();
                    self.units.time = Some(
                        UnitNote::new("none", 1.0, UnitSource::Synthesised)
                            .with_note(format!("no time column; times synthesised at {rate} Hz")),
                    );
                }
            }
            Mode::MotionCal(state) => {
                timestamps = false;
                if let Some(p) = state.pending.take() {
                    self.out.push(p);
                }
                if state.other_lines > 0 {
                    let n = state.other_lines;
                    let first = state.first_other.clone();
                    self.warnings.push_with(Kind::Format, || match first {
                        Some((l, t)) => {
                            format!("{n} other log line(s) ignored (first: line {l}: \"{t}\")")
                        }
                        None => format!("{n} other log line(s) ignored"),
                    });
                }
                let (r, u, p) = (state.raw_lines, state.uni_lines, state.paired);
                if r + u > 0 {
                    self.warnings.push(
                        Kind::Format,
                        format!(
                            "{r} Raw: and {u} Uni: lines; {p} pairs merged (the Uni: values are used)"
                        ),
                    );
                }
                if state.orientation_lines > 0 {
                    let (n, e) = (state.orientation_lines, state.orientation_index);
                    self.warnings.push(
                        Kind::Format,
                        format!(
                            "{n} Orientation:/Quaternion: lines; {e} device orientations \
                             (earth_from_body, NED)"
                        ),
                    );
                }
            }
            Mode::MagXyz(_) => timestamps = false,
            Mode::XImu3(_) | Mode::Detecting | Mode::Failed(_) => {}
        }
        let format = self.format.unwrap_or(FormatKind::GenericCsv);
        if self.out.is_empty() && self.taken == 0 && !self.orientations.is_empty() {
            let n = self.orientations.len();
            return Err(ParseError::NoSamples {
                format,
                reason: format!(
                    "an orientation-only stream: {n} device orientations and no sensor samples"
                ),
            });
        }
        if self.out.is_empty() && self.taken == 0 {
            let reason = self
                .warnings
                .clone()
                .into_messages()
                .into_iter()
                .next()
                .unwrap_or_else(|| "no data rows".into());
            return Err(ParseError::NoSamples { format, reason });
        }
        // Sensors actually seen (in the samples taken, when they were analysed, and the rest).
        let mut seen = self.running.seen();
        for s in &self.out {
            seen.gyro |= s.gyro_rad_per_s.is_some();
            seen.accel |= s.accel_m_per_s2.is_some();
            seen.mag |= s.mag_ut.is_some();
            if seen.gyro && seen.accel && seen.mag {
                break;
            }
        }
        if self.out.is_empty() && !self.analyse_taken {
            seen = self.sensors;
        }
        let sensors = Sensors {
            gyro: self.sensors.gyro && seen.gyro,
            accel: self.sensors.accel && seen.accel,
            mag: self.sensors.mag && seen.mag,
        };
        if !sensors.gyro {
            self.units.gyro = None;
        }
        if !sensors.accel {
            self.units.accel = None;
        }
        if !sensors.mag {
            self.units.mag = None;
        }
        let assumed_rate_hz = self.options.assumed_rate_or_default_hz();
        Ok(Parsed {
            format,
            samples: self.out,
            orientations: self.orientations,
            sensors,
            units: self.units,
            warnings: self.warnings,
            timestamps,
            assumed_rate_hz,
            running: self.running,
        })
    }

    /// The sensors [`LineParser::finish`] will report, once no sample can change them: the
    /// format is known and every sensor it has showed in a sample taken (and analysed).
    pub(crate) fn settled_sensors(&self) -> Option<Sensors> {
        if self.format.is_none() || self.failure().is_some() || self.running.count() == 0 {
            return None;
        }
        let (h, seen) = (self.sensors, self.running.seen());
        ((!h.gyro || seen.gyro) && (!h.accel || seen.accel) && (!h.mag || seen.mag)).then_some(h)
    }
}

fn scale_sample(s: ImuSample, sc: Scales, synthesise_time: bool, rate_hz: f64) -> ImuSample {
    ImuSample {
        time_secs: if synthesise_time {
            s.time_secs / rate_hz
        } else {
            s.time_secs * sc.time
        },
        gyro_rad_per_s: s.gyro_rad_per_s.map(|v| v * sc.gyro),
        accel_m_per_s2: s.accel_m_per_s2.map(|v| v * sc.accel),
        mag_ut: s.mag_ut.map(|v| v * sc.mag),
    }
}

/// The `col`-th field of a line (for messages).
fn field_at(line: &[u8], delim: Delim, col: usize) -> Option<&[u8]> {
    split_fields(line, delim).get(col).copied()
}

impl ParseOptions {
    /// [`ParseOptions::assumed_rate_hz`] if it is a finite rate > 0, else
    /// [`super::DEFAULT_ASSUMED_RATE_HZ`].
    pub(crate) fn assumed_rate_or_default_hz(&self) -> f64 {
        match self.assumed_rate_hz {
            Some(r) if r.is_finite() && r > 0.0 => r,
            _ => super::DEFAULT_ASSUMED_RATE_HZ,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_most_frequent_delimiter_wins_and_ties_go_to_comma_then_semicolon() {
        assert_eq!(detect_delim(b"1 2  3"), Delim::Whitespace);
        assert_eq!(detect_delim(b"1,2,3;4\t5"), Delim::Byte(b','));
        assert_eq!(detect_delim(b"1;2;3,4\t5"), Delim::Byte(b';'));
        assert_eq!(detect_delim(b"1\t2\t3,4;5"), Delim::Byte(b'\t'));
        assert_eq!(detect_delim(b"1,2\t3"), Delim::Byte(b','));
        assert_eq!(detect_delim(b"1,2;3"), Delim::Byte(b','));
        assert_eq!(detect_delim(b"1;2\t3"), Delim::Byte(b';'));
        assert_eq!(detect_delim(b"1,2;3\t4"), Delim::Byte(b','));
    }
}
