//! The line-level parser: detects the format from the first meaningful lines, then turns each
//! line into a sample. It sees whole lines (without the line ending) in order, so its output
//! does not depend on how the bytes were chunked.

use memchr::memmem;
use nalgebra::Vector3;

use super::header::{self, Column, Sensor, Target};
use super::number::{parse_field, parse_prefix};
use super::units::{
    self, AccelUnit, AnyUnit, GyroUnit, MagUnit, UnitNote, UnitSource, UnitsReport,
};
use super::warnings::{Kind, Warnings, snippet};
use super::{FormatKind, ImuSample, ParseError, ParseOptions, Sensors};
use crate::STANDARD_GRAVITY_M_PER_S2;

/// Lines of non-data text tolerated before the format must be known.
const MAX_DETECT_LINES: u64 = 1000;
/// Rows buffered (in source units) while waiting to infer units from their magnitudes.
const INFER_ROWS: usize = 4096;

// MotionCal / Adafruit_Sensor_Calibration `Raw:` scales. MotionCal's receiver defines them in
// PaulStoffregen/MotionCal `imuread.h`: G_PER_COUNT = 1/8192 (g), DEG_PER_SEC_PER_COUNT = 1/16,
// UT_PER_COUNT = 0.1. The Adafruit sender (adafruit/Adafruit_AHRS
// `examples/calibration/calibration.ino`, with Adafruit_Sensor_Calibration) prints
// `int(accel_m_s2 * 8192 / 9.8)`, `int(gyro_rad_s * SENSORS_RADS_TO_DPS * 16)` and
// `int(mag_ut * 10)`, i.e. the same scales with g taken as 9.8 m/s² (0.07 % off standard
// gravity; we follow the receiver's definition in g and convert with standard gravity). Its
// `Uni:` line prints the same reading in Adafruit unified-sensor units: m/s², rad/s, µT.
const MOTIONCAL_ACCEL_COUNTS_PER_G: f64 = 8192.0;
const MOTIONCAL_GYRO_COUNTS_PER_DEG_S: f64 = 16.0;
const MOTIONCAL_MAG_COUNTS_PER_UT: f64 = 10.0;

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
    control > 0 && (control * 20 > line.len() || memchr::memchr(0, line).is_some())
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
}

#[derive(Debug)]
enum Mode {
    Detecting,
    Csv(Box<CsvState>),
    MagXyz(XyzState),
    MotionCal(MotionCalState),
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
    units: UnitsReport,
    sensors: Sensors,
    skipped_text: u64,
    first_skipped: Option<(u64, String)>,
    binary_lines: u64,
    nonblank_lines: u64,
    /// Samples already handed out by [`LineParser::take`].
    taken: u64,
}

/// Everything the parser produced, for assembling a [`super::Recording`].
pub(crate) struct Parsed {
    pub format: FormatKind,
    pub samples: Vec<ImuSample>,
    pub sensors: Sensors,
    pub units: UnitsReport,
    pub warnings: Warnings,
    pub timestamps: bool,
    pub assumed_rate_hz: f64,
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
            units: UnitsReport::default(),
            sensors: Sensors::default(),
            skipped_text: 0,
            first_skipped: None,
            binary_lines: 0,
            nonblank_lines: 0,
            taken: 0,
        }
    }

    /// Move out the samples ready so far (live streams).
    pub(crate) fn take(&mut self) -> Vec<ImuSample> {
        self.taken += self.out.len() as u64;
        std::mem::take(&mut self.out)
    }

    /// The format, once detected.
    pub(crate) fn format(&self) -> Option<FormatKind> {
        self.format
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

    /// One line without its line ending (a trailing `\r` is removed here). `last` is true for a
    /// final line that had no newline.
    pub(crate) fn line(&mut self, mut line: &[u8], truncated: bool) {
        self.line_no += 1;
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
                        "no header, data row or Raw:/Uni: line in the first {MAX_DETECT_LINES} \
                         lines"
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
        if looks_binary(trimmed) {
            self.binary_lines += 1;
            if self.first_skipped.is_none() {
                self.first_skipped = Some((self.line_no, snippet(trimmed, 40)));
            }
            self.skipped_text += 1;
            self.count_detect_line();
            return;
        }
        // MotionCal serial lines may follow any amount of log text.
        if memmem::find(trimmed, b"Raw:").is_some() || memmem::find(trimmed, b"Uni:").is_some() {
            self.start_motioncal();
            self.motioncal_line(trimmed, truncated);
            return;
        }
        let delim = detect_delim(trimmed);
        let fields = split_fields(trimmed, delim);
        let numeric = fields.iter().all(|f| parse_slow(f, delim).is_some());
        if numeric {
            if fields.len() == 3 {
                self.start_xyz(delim);
                self.xyz_line(trimmed, truncated);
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
        self.skipped_text += 1;
        if self.first_skipped.is_none() {
            self.first_skipped = Some((self.line_no, snippet(trimmed, 60)));
        }
        self.count_detect_line();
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

    // ----- CSV with a header -------------------------------------------------------------

    fn try_header(&mut self, line: &[u8], delim: Delim) -> bool {
        let Ok(text) = std::str::from_utf8(line) else {
            return false;
        };
        let cells: Vec<&str> = match delim {
            Delim::Byte(b) => text.split(char::from(b)).collect(),
            Delim::Whitespace => text.split_ascii_whitespace().collect(),
        };
        let columns: Vec<Column> = cells.iter().map(|c| header::classify(c)).collect();
        let recognised_axes = columns
            .iter()
            .filter(|c| matches!(c.target, Target::Axis(..)))
            .count();
        if recognised_axes < 3 {
            return false;
        }
        let format = if header::is_xio_layout(&cells) {
            FormatKind::XioCsv
        } else {
            FormatKind::GenericCsv
        };
        self.note_skipped_text();
        self.start_csv(format, delim, columns);
        true
    }

    fn start_csv(&mut self, format: FormatKind, delim: Delim, columns: Vec<Column>) {
        let line = self.line_no;
        let mut slots = vec![IGNORE; columns.len()];
        let mut seen: [Option<usize>; 10] = [None; 10];
        let mut ignored = Vec::new();
        for (i, c) in columns.iter().enumerate() {
            let s = slot_of(c.target);
            if s == IGNORE {
                if !c.name.trim().is_empty() {
                    ignored.push(c.name.clone());
                }
                continue;
            }
            if let Some(first) = seen[usize::from(s)] {
                let (name, first_name) = (c.name.clone(), columns[first].name.clone());
                self.warnings.push_with(Kind::Format, || {
                    format!(
                        "line {line}, column {} (\"{name}\"): same quantity as column {} \
                         (\"{first_name}\"); ignored",
                        i + 1,
                        first + 1
                    )
                });
                continue;
            }
            seen[usize::from(s)] = Some(i);
            slots[i] = s;
        }
        // A sensor needs all three axes.
        let mut sensors = Sensors::default();
        for (sensor, base, name) in [
            (Sensor::Gyro, 1, "gyroscope"),
            (Sensor::Accel, 4, "accelerometer"),
            (Sensor::Mag, 7, "magnetometer"),
        ] {
            let have = (base..base + 3).filter(|&s| seen[s].is_some()).count();
            if have == 3 {
                match sensor {
                    Sensor::Gyro => sensors.gyro = true,
                    Sensor::Accel => sensors.accel = true,
                    Sensor::Mag => sensors.mag = true,
                }
            } else if have > 0 {
                self.warnings.push_with(Kind::Format, || {
                    format!("line {line}: only {have} of the 3 {name} axes have a column; {name} ignored")
                });
                for s in base..base + 3 {
                    if let Some(col) = seen[s] {
                        slots[col] = IGNORE;
                        seen[s] = None;
                    }
                }
            }
        }
        if !ignored.is_empty() {
            let list = ignored.join(", ");
            self.warnings.push_with(Kind::Format, || {
                format!("line {line}: columns not used: {list}")
            });
        }
        let has_time = seen[0].is_some();
        // Units: header, then options, else inferred later.
        let unit_of = |slot: usize| seen[slot].and_then(|c| columns[c].unit);
        let mut units = PendingUnits::default();
        let opts = &self.options;
        if has_time {
            units.time = match unit_of(0) {
                Some(AnyUnit::Time(u)) => {
                    Some(UnitNote::new(u.label(), u.to_secs(), UnitSource::Header))
                }
                _ => opts
                    .time_unit
                    .map(|u| UnitNote::new(u.label(), u.to_secs(), UnitSource::Options)),
            };
        }
        let axis_unit = |base: usize| -> Option<AnyUnit> {
            let u = unit_of(base);
            if (base..base + 3).all(|s| unit_of(s) == u) {
                u
            } else {
                None
            }
        };
        if sensors.gyro {
            units.gyro = match axis_unit(1) {
                Some(AnyUnit::Gyro(u)) => Some(UnitNote::new(
                    u.label(),
                    u.to_rad_per_s(),
                    UnitSource::Header,
                )),
                _ => opts
                    .gyro_unit
                    .map(|u| UnitNote::new(u.label(), u.to_rad_per_s(), UnitSource::Options)),
            };
        }
        if sensors.accel {
            units.accel = match axis_unit(4) {
                Some(AnyUnit::Accel(u)) => Some(UnitNote::new(
                    u.label(),
                    u.to_m_per_s2(),
                    UnitSource::Header,
                )),
                _ => opts
                    .accel_unit
                    .map(|u| UnitNote::new(u.label(), u.to_m_per_s2(), UnitSource::Options)),
            };
        }
        if sensors.mag {
            units.mag = match axis_unit(7) {
                Some(AnyUnit::Mag(u)) => {
                    let note = UnitNote::new(u.label(), u.to_ut(), UnitSource::Header);
                    if u == MagUnit::Unscaled {
                        self.warnings.push(
                            Kind::Units,
                            format!(
                                "line {line}: magnetometer in arbitrary units (a.u./counts): \
                                 values kept unscaled, not uT"
                            ),
                        );
                    }
                    Some(note)
                }
                _ => opts
                    .mag_unit
                    .map(|u| UnitNote::new(u.label(), u.to_ut(), UnitSource::Options)),
            };
        }
        // Header units win over options; say so when they disagree.
        self.check_option_conflicts(&units);
        self.format = Some(format);
        self.sensors = sensors;
        let mut state = CsvState {
            delim,
            slots,
            names: columns.into_iter().map(|c| c.name).collect(),
            header_fields: 0,
            has_time,
            sensors,
            units,
            scales: None,
            raw: Vec::new(),
            last_raw_time: None,
            rows: 0,
        };
        state.header_fields = state.names.len();
        state.scales = Self::scales_if_known(&state);
        if !has_time {
            let rate = self.options.assumed_rate_hz();
            self.warnings.push(
                Kind::Timing,
                format!("line {line}: no time column; times synthesised at an assumed {rate} Hz"),
            );
        }
        self.mode = Mode::Csv(Box::new(state));
    }

    fn check_option_conflicts(&mut self, units: &PendingUnits) {
        let o = &self.options;
        let mut notes = Vec::new();
        if let (Some(u), Some(n)) = (o.gyro_unit, &units.gyro)
            && n.determined_by == UnitSource::Header
            && u.label() != n.source_unit
        {
            notes.push(format!(
                "gyroscope: header says {}, options {}",
                n.source_unit,
                u.label()
            ));
        }
        if let (Some(u), Some(n)) = (o.accel_unit, &units.accel)
            && n.determined_by == UnitSource::Header
            && u.label() != n.source_unit
        {
            notes.push(format!(
                "accelerometer: header says {}, options {}",
                n.source_unit,
                u.label()
            ));
        }
        if let (Some(u), Some(n)) = (o.mag_unit, &units.mag)
            && n.determined_by == UnitSource::Header
            && u.label() != n.source_unit
        {
            notes.push(format!(
                "magnetometer: header says {}, options {}",
                n.source_unit,
                u.label()
            ));
        }
        for n in notes {
            self.warnings
                .push(Kind::Units, format!("{n}; the header's unit is used"));
        }
    }

    fn scales_if_known(state: &CsvState) -> Option<Scales> {
        let get = |present: bool, note: &Option<UnitNote>| -> Option<f64> {
            if present {
                note.as_ref().map(|n| n.scale_to_si)
            } else {
                Some(1.0)
            }
        };
        Some(Scales {
            time: get(state.has_time, &state.units.time)?,
            gyro: get(state.sensors.gyro, &state.units.gyro)?,
            accel: get(state.sensors.accel, &state.units.accel)?,
            mag: get(state.sensors.mag, &state.units.mag)?,
        })
    }

    fn csv_row(&mut self, line: &[u8], truncated: bool) {
        let Mode::Csv(state) = &mut self.mode else {
            return;
        };
        let line_no = self.line_no;
        if line.trim_ascii().is_empty() {
            return;
        }
        let delim = state.delim;
        let mut vals = [0.0f64; 10];
        let mut present: u16 = 0;
        let mut bad: u16 = 0;
        let mut fields = 0usize;
        match delim {
            Delim::Byte(d) => {
                let mut pos = 0usize;
                loop {
                    let slot = state.slots.get(fields).copied().unwrap_or(IGNORE);
                    let rest = &line[pos..];
                    let end;
                    if slot == IGNORE {
                        end = memchr::memchr(d, rest).map_or(line.len(), |e| pos + e);
                    } else if let Some((v, n)) = parse_prefix(rest)
                        && (n == rest.len() || rest[n] == d)
                    {
                        vals[usize::from(slot)] = v;
                        present |= 1 << slot;
                        end = pos + n;
                    } else {
                        end = memchr::memchr(d, rest).map_or(line.len(), |e| pos + e);
                        let field = &line[pos..end];
                        match parse_slow(field, delim) {
                            Some(v) => {
                                vals[usize::from(slot)] = v;
                                present |= 1 << slot;
                            }
                            None => {
                                if !trim(field).is_empty() {
                                    bad |= 1 << slot;
                                }
                            }
                        }
                    }
                    fields += 1;
                    if end >= line.len() {
                        break;
                    }
                    pos = end + 1;
                }
            }
            Delim::Whitespace => {
                for field in line
                    .split(|b| *b == b' ' || *b == b'\t')
                    .filter(|f| !f.is_empty())
                {
                    let slot = state.slots.get(fields).copied().unwrap_or(IGNORE);
                    if slot != IGNORE {
                        match parse_slow(field, delim) {
                            Some(v) => {
                                vals[usize::from(slot)] = v;
                                present |= 1 << slot;
                            }
                            None => bad |= 1 << slot,
                        }
                    }
                    fields += 1;
                }
            }
        }
        // Non-finite values are treated as missing.
        let mut nonfinite: u16 = 0;
        for s in 0..10u16 {
            if present & (1 << s) != 0 && !vals[usize::from(s)].is_finite() {
                present &= !(1 << s);
                nonfinite |= 1 << s;
            }
        }
        if present == 0 {
            // Nothing numeric at all: a text line (a repeated header, a comment, garbage).
            let text = snippet(line, 60);
            let kind = if truncated {
                Kind::Truncated
            } else {
                Kind::TextLine
            };
            self.warnings.push_with(kind, || {
                format!("line {line_no}: not a data row, skipped: \"{text}\"")
            });
            return;
        }
        if fields != state.header_fields
            && !(fields == state.header_fields + 1 && line.last() == Some(&b','))
        {
            let (h, n) = (state.header_fields, fields);
            let kind = if truncated {
                Kind::Truncated
            } else {
                Kind::ColumnCount
            };
            self.warnings.push_with(kind, || {
                if truncated {
                    format!(
                        "line {line_no}: last line is truncated ({n} of {h} fields, no newline)"
                    )
                } else {
                    format!("line {line_no}: {n} fields where the header has {h}")
                }
            });
        }
        if bad != 0 || nonfinite != 0 {
            for (col, &s) in state.slots.iter().enumerate() {
                if s == IGNORE {
                    continue;
                }
                let kind = if bad & (1 << s) != 0 {
                    Kind::BadNumber
                } else if nonfinite & (1 << s) != 0 {
                    Kind::NonFinite
                } else {
                    continue;
                };
                let name = state.names.get(col).cloned().unwrap_or_default();
                let field = field_at(line, delim, col)
                    .map(|f| snippet(f, 30))
                    .unwrap_or_default();
                self.warnings.push_with(kind, || match kind {
                    Kind::BadNumber => format!(
                        "line {line_no}, column {} ({name}): not a number: \"{field}\"",
                        col + 1
                    ),
                    _ => format!(
                        "line {line_no}, column {} ({name}): {field} treated as missing",
                        col + 1
                    ),
                });
            }
        }
        // Time.
        let time_raw = if state.has_time {
            if present & 1 == 0 {
                self.warnings.push_with(Kind::BadNumber, || {
                    format!("line {line_no}: no valid time; row skipped")
                });
                return;
            }
            vals[0]
        } else {
            state.rows as f64
        };
        let axis = |base: usize| -> Option<Vector3<f64>> {
            let mask = 0b111u16 << base;
            (present & mask == mask)
                .then(|| Vector3::new(vals[base], vals[base + 1], vals[base + 2]))
        };
        let sample = ImuSample {
            time_secs: time_raw,
            gyro_rad_per_s: if state.sensors.gyro { axis(1) } else { None },
            accel_m_per_s2: if state.sensors.accel { axis(4) } else { None },
            mag_ut: if state.sensors.mag { axis(7) } else { None },
        };
        if sample.gyro_rad_per_s.is_none()
            && sample.accel_m_per_s2.is_none()
            && sample.mag_ut.is_none()
        {
            self.warnings.push_with(Kind::BadNumber, || {
                format!("line {line_no}: no complete sensor reading; row skipped")
            });
            return;
        }
        // Time order (on raw values: the scale is positive so order is the same).
        if state.has_time {
            if let Some(prev) = state.last_raw_time
                && time_raw <= prev
            {
                self.warnings.push_with(Kind::Time, || {
                    if time_raw == prev {
                        format!("line {line_no}: time {time_raw} repeats the previous row's")
                    } else {
                        format!("line {line_no}: time goes backwards ({time_raw} after {prev})")
                    }
                });
            }
            state.last_raw_time = Some(time_raw);
        }
        state.rows += 1;
        match state.scales {
            Some(sc) => self.out.push(scale_sample(
                sample,
                sc,
                !state.has_time,
                self.options.assumed_rate_hz(),
            )),
            None => {
                state.raw.push(sample);
                if state.raw.len() >= INFER_ROWS {
                    self.resolve_units();
                }
            }
        }
    }

    /// Decide the units still unknown from the buffered rows, then release them.
    fn resolve_units(&mut self) {
        let Mode::Csv(state) = &mut self.mode else {
            return;
        };
        if state.scales.is_some() {
            return;
        }
        let mut notes: Vec<(String, String)> = Vec::new();
        if state.has_time && state.units.time.is_none() {
            let mut steps: Vec<f64> = state
                .raw
                .windows(2)
                .map(|w| w[1].time_secs - w[0].time_secs)
                .filter(|d| *d > 0.0)
                .collect();
            let (u, why) = units::infer_time(&mut steps);
            notes.push(("time".into(), format!("{} ({why})", u.label())));
            state.units.time =
                Some(UnitNote::new(u.label(), u.to_secs(), UnitSource::Inferred).with_note(why));
        }
        if state.sensors.gyro && state.units.gyro.is_none() {
            let mut norms: Vec<f64> = state
                .raw
                .iter()
                .filter_map(|s| s.gyro_rad_per_s)
                .map(|v| v.norm())
                .collect();
            let accel: Vec<Vector3<f64>> =
                state.raw.iter().filter_map(|s| s.accel_m_per_s2).collect();
            let at_rest = units::accel_at_rest(&accel);
            let (u, why): (GyroUnit, String) = units::infer_gyro(&mut norms, at_rest);
            notes.push(("gyroscope".into(), format!("{} ({why})", u.label())));
            state.units.gyro = Some(
                UnitNote::new(u.label(), u.to_rad_per_s(), UnitSource::Inferred).with_note(why),
            );
        }
        if state.sensors.accel && state.units.accel.is_none() {
            let mut norms: Vec<f64> = state
                .raw
                .iter()
                .filter_map(|s| s.accel_m_per_s2)
                .map(|v| v.norm())
                .collect();
            let (u, why): (AccelUnit, String) = units::infer_accel(&mut norms);
            notes.push(("accelerometer".into(), format!("{} ({why})", u.label())));
            state.units.accel = Some(
                UnitNote::new(u.label(), u.to_m_per_s2(), UnitSource::Inferred).with_note(why),
            );
        }
        if state.sensors.mag && state.units.mag.is_none() {
            let mut norms: Vec<f64> = state
                .raw
                .iter()
                .filter_map(|s| s.mag_ut)
                .map(|v| v.norm())
                .collect();
            let (u, why): (MagUnit, String) = units::infer_mag(&mut norms);
            notes.push(("magnetometer".into(), format!("{} ({why})", u.label())));
            let source = if u == MagUnit::Unscaled {
                UnitSource::Unknown
            } else {
                UnitSource::Inferred
            };
            state.units.mag = Some(UnitNote::new(u.label(), u.to_ut(), source).with_note(why));
        }
        let n = state.raw.len();
        for (what, note) in notes {
            self.warnings.push(
                Kind::Units,
                format!("{what} unit not stated: inferred {note} from the first {n} rows; pass explicit units to override"),
            );
        }
        let Mode::Csv(state) = &mut self.mode else {
            return;
        };
        let sc = Self::scales_if_known(state).unwrap_or(Scales {
            time: 1.0,
            gyro: 1.0,
            accel: 1.0,
            mag: 1.0,
        });
        state.scales = Some(sc);
        let synth = !state.has_time;
        let rate = self.options.assumed_rate_hz();
        self.out.extend(
            state
                .raw
                .drain(..)
                .map(|s| scale_sample(s, sc, synth, rate)),
        );
    }

    // ----- headerless x,y,z ------------------------------------------------------------------

    fn start_xyz(&mut self, delim: Delim) {
        self.note_skipped_text();
        self.format = Some(FormatKind::MagXyz);
        self.sensors = Sensors {
            gyro: false,
            accel: false,
            mag: true,
        };
        let rate = self.options.assumed_rate_hz();
        let line = self.line_no;
        match self.options.mag_unit {
            Some(u) => {
                self.units.mag = Some(UnitNote::new(u.label(), u.to_ut(), UnitSource::Options));
            }
            None => {
                self.units.mag = Some(
                    UnitNote::new(MagUnit::Unscaled.label(), 1.0, UnitSource::Unknown).with_note(
                        "headerless x,y,z: unit unknown, values kept as they are".into(),
                    ),
                );
                self.warnings.push(
                    Kind::Units,
                    format!(
                        "line {line}: headerless x,y,z data taken as magnetometer readings of \
                         unknown unit: kept unscaled (counts), not uT; pass a magnetometer unit \
                         to scale them"
                    ),
                );
            }
        }
        self.units.time = Some(
            UnitNote::new("none", 1.0, UnitSource::Synthesised)
                .with_note(format!("no timestamps; times synthesised at {rate} Hz")),
        );
        self.warnings.push(
            Kind::Timing,
            format!("line {line}: no timestamps; times synthesised at an assumed {rate} Hz"),
        );
        self.mode = Mode::MagXyz(XyzState { delim, index: 0 });
    }

    fn xyz_line(&mut self, line: &[u8], truncated: bool) {
        let Mode::MagXyz(state) = &mut self.mode else {
            return;
        };
        let line_no = self.line_no;
        if line.trim_ascii().is_empty() {
            return;
        }
        let fields = split_fields(line.trim_ascii(), state.delim);
        let values: Vec<Option<f64>> = fields.iter().map(|f| parse_slow(f, state.delim)).collect();
        if fields.len() != 3 {
            let kind = if truncated {
                Kind::Truncated
            } else {
                Kind::ColumnCount
            };
            let n = fields.len();
            self.warnings.push_with(kind, || {
                format!("line {line_no}: {n} fields where x,y,z needs 3; skipped")
            });
            return;
        }
        for (i, v) in values.iter().enumerate() {
            match v {
                None => {
                    let text = snippet(fields[i], 30);
                    self.warnings.push_with(Kind::BadNumber, || {
                        format!(
                            "line {line_no}, column {}: not a number: \"{text}\"; row skipped",
                            i + 1
                        )
                    });
                    return;
                }
                Some(v) if !v.is_finite() => {
                    self.warnings.push_with(Kind::NonFinite, || {
                        format!("line {line_no}, column {}: {v}; row skipped", i + 1)
                    });
                    return;
                }
                Some(_) => {}
            }
        }
        let scale = self.units.mag.as_ref().map_or(1.0, |n| n.scale_to_si);
        let v = Vector3::new(
            values[0].unwrap_or(0.0),
            values[1].unwrap_or(0.0),
            values[2].unwrap_or(0.0),
        ) * scale;
        let t = state.index as f64 / self.options.assumed_rate_hz();
        state.index += 1;
        self.out.push(ImuSample {
            time_secs: t,
            gyro_rad_per_s: None,
            accel_m_per_s2: None,
            mag_ut: Some(v),
        });
    }

    // ----- MotionCal ---------------------------------------------------------------------

    fn start_motioncal(&mut self) {
        self.note_skipped_text();
        self.format = Some(FormatKind::MotionCal);
        self.sensors = Sensors {
            gyro: true,
            accel: true,
            mag: true,
        };
        let rate = self.options.assumed_rate_hz();
        self.units.time = Some(
            UnitNote::new("none", 1.0, UnitSource::Synthesised)
                .with_note(format!("no timestamps; times synthesised at {rate} Hz")),
        );
        self.units.gyro = Some(UnitNote::new(
            "1/16 deg/s counts (Raw:) or rad/s (Uni:)",
            std::f64::consts::PI / 180.0 / MOTIONCAL_GYRO_COUNTS_PER_DEG_S,
            UnitSource::Protocol,
        ));
        self.units.accel = Some(UnitNote::new(
            "1/8192 g counts (Raw:) or m/s^2 (Uni:)",
            STANDARD_GRAVITY_M_PER_S2 / MOTIONCAL_ACCEL_COUNTS_PER_G,
            UnitSource::Protocol,
        ));
        self.units.mag = Some(UnitNote::new(
            "0.1 uT counts (Raw:) or uT (Uni:)",
            1.0 / MOTIONCAL_MAG_COUNTS_PER_UT,
            UnitSource::Protocol,
        ));
        let line = self.line_no;
        self.warnings.push(
            Kind::Timing,
            format!("line {line}: MotionCal serial data has no timestamps; times synthesised at an assumed {rate} Hz"),
        );
        self.mode = Mode::MotionCal(MotionCalState::default());
    }

    fn motioncal_line(&mut self, line: &[u8], truncated: bool) {
        let Mode::MotionCal(state) = &mut self.mode else {
            return;
        };
        let line_no = self.line_no;
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() {
            return;
        }
        let raw_at = memmem::find(trimmed, b"Raw:");
        let uni_at = memmem::find(trimmed, b"Uni:");
        let (is_raw, payload) = match (raw_at, uni_at) {
            (Some(r), _) => (true, &trimmed[r + 4..]),
            (None, Some(u)) => (false, &trimmed[u + 4..]),
            (None, None) => {
                // Cal1:/Cal2: echoes and any other log text.
                if !(trimmed.starts_with(b"Cal1:") || trimmed.starts_with(b"Cal2:")) {
                    state.other_lines += 1;
                    if state.first_other.is_none() {
                        state.first_other = Some((line_no, snippet(trimmed, 60)));
                    }
                }
                return;
            }
        };
        let fields: Vec<&[u8]> = payload.split(|b| *b == b',').collect();
        let values: Vec<Option<f64>> = fields
            .iter()
            .map(|f| parse_slow(f, Delim::Byte(b',')))
            .collect();
        let tag = if is_raw { "Raw:" } else { "Uni:" };
        if fields.len() != 9 || values.iter().any(Option::is_none) {
            let n = fields.len();
            let kind = if truncated {
                Kind::Truncated
            } else if n != 9 {
                Kind::ColumnCount
            } else {
                Kind::BadNumber
            };
            let text = snippet(trimmed, 60);
            self.warnings.push_with(kind, || {
                format!("line {line_no}: {tag} line needs 9 numbers, found {n} fields: \"{text}\"; skipped")
            });
            return;
        }
        let v: Vec<f64> = values.into_iter().map(|x| x.unwrap_or(0.0)).collect();
        if v.iter().any(|x| !x.is_finite()) {
            self.warnings.push_with(Kind::NonFinite, || {
                format!("line {line_no}: {tag} line has NaN/inf; skipped")
            });
            return;
        }
        let (accel, gyro, mag) = if is_raw {
            (
                Vector3::new(v[0], v[1], v[2])
                    * (STANDARD_GRAVITY_M_PER_S2 / MOTIONCAL_ACCEL_COUNTS_PER_G),
                Vector3::new(v[3], v[4], v[5])
                    * (std::f64::consts::PI / 180.0 / MOTIONCAL_GYRO_COUNTS_PER_DEG_S),
                Vector3::new(v[6], v[7], v[8]) / MOTIONCAL_MAG_COUNTS_PER_UT,
            )
        } else {
            (
                Vector3::new(v[0], v[1], v[2]),
                Vector3::new(v[3], v[4], v[5]),
                Vector3::new(v[6], v[7], v[8]),
            )
        };
        let rate = self.options.assumed_rate_hz();
        if is_raw {
            state.raw_lines += 1;
            if let Some(prev) = state.pending.take() {
                self.out.push(prev);
            }
            let t = state.index as f64 / rate;
            state.index += 1;
            state.pending = Some(ImuSample {
                time_secs: t,
                gyro_rad_per_s: Some(gyro),
                accel_m_per_s2: Some(accel),
                mag_ut: Some(mag),
            });
        } else {
            state.uni_lines += 1;
            if let Some(mut prev) = state.pending.take() {
                // The Uni: twin of the Raw: line before it: the same reading in SI, rounded
                // rather than truncated, so it replaces the counts.
                prev.gyro_rad_per_s = Some(gyro);
                prev.accel_m_per_s2 = Some(accel);
                prev.mag_ut = Some(mag);
                state.paired += 1;
                self.out.push(prev);
            } else {
                let t = state.index as f64 / rate;
                state.index += 1;
                self.out.push(ImuSample {
                    time_secs: t,
                    gyro_rad_per_s: Some(gyro),
                    accel_m_per_s2: Some(accel),
                    mag_ut: Some(mag),
                });
            }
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
                        reason:
                            "no header with sensor columns, no x,y,z rows and no Raw:/Uni: lines"
                                .into(),
                    }
                };
                return Err(err);
            }
            Mode::Failed(e) => return Err(e.clone()),
            _ => {}
        }
        self.resolve_units();
        let mut timestamps = true;
        match &mut self.mode {
            Mode::Csv(state) => {
                timestamps = state.has_time;
                self.units.time = state.units.time.clone();
                self.units.gyro = state.units.gyro.clone();
                self.units.accel = state.units.accel.clone();
                self.units.mag = state.units.mag.clone();
                if !state.has_time {
                    let rate = self.options.assumed_rate_hz();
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
                self.warnings.push(
                    Kind::Format,
                    format!(
                        "{r} Raw: and {u} Uni: lines; {p} pairs merged (the Uni: values are used)"
                    ),
                );
            }
            Mode::MagXyz(_) => timestamps = false,
            Mode::Detecting | Mode::Failed(_) => {}
        }
        let format = self.format.unwrap_or(FormatKind::GenericCsv);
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
        // Sensors actually seen.
        let mut seen = Sensors::default();
        for s in &self.out {
            seen.gyro |= s.gyro_rad_per_s.is_some();
            seen.accel |= s.accel_m_per_s2.is_some();
            seen.mag |= s.mag_ut.is_some();
            if seen.gyro && seen.accel && seen.mag {
                break;
            }
        }
        if self.out.is_empty() {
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
        let assumed_rate_hz = self.options.assumed_rate_hz();
        Ok(Parsed {
            format,
            samples: self.out,
            sensors,
            units: self.units,
            warnings: self.warnings,
            timestamps,
            assumed_rate_hz,
        })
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
    pub(crate) fn assumed_rate_hz(&self) -> f64 {
        match self.assumed_rate_hz {
            Some(r) if r.is_finite() && r > 0.0 => r,
            _ => super::DEFAULT_ASSUMED_RATE_HZ,
        }
    }
}
