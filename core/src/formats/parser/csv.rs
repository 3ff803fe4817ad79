//! CSV with a header: column mapping, the row fast path, and unit resolution.

use nalgebra::Vector3;

use super::{
    CsvState, Delim, IGNORE, INFER_ROWS, LineParser, Mode, PendingUnits, Scales, field_at,
    parse_slow, scale_sample, slot_of, trim,
};
use crate::formats::header::{self, Column, Sensor, Target};
use crate::formats::number::parse_prefix;
use crate::formats::units::{self, AccelUnit, AnyUnit, GyroUnit, MagUnit, UnitNote, UnitSource};
use crate::formats::warnings::{Kind, snippet};
use crate::formats::{FormatKind, ImuSample, ParseError, Sensors};

impl LineParser {
    pub(super) fn try_header(&mut self, line: &[u8], delim: Delim) -> bool {
        let Ok(text) = std::str::from_utf8(line) else {
            return false;
        };
        let cells: Vec<&str> = match delim {
            Delim::Byte(b) => text.split(char::from(b)).collect(),
            Delim::Whitespace => text.split_ascii_whitespace().collect(),
        };
        if header::is_quaternion_header(&cells) {
            self.mode = Mode::Failed(ParseError::UnknownFormat {
                line: self.line_no,
                reason: "an orientation file (W,X,Y,Z quaternion columns), not IMU sensor data"
                    .into(),
            });
            return true;
        }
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
        self.understood += 1;
        true
    }

    // Indexing guarded by construction: `seen` has a place per value slot (`slot_of` gives
    // 0..10, `IGNORE` is skipped), `slots` one per column, and the column indices come from
    // `enumerate` over `columns`. No byte of the file picks an index.
    #[expect(
        clippy::indexing_slicing,
        reason = "every index is in bounds by construction"
    )]
    pub(super) fn start_csv(&mut self, format: FormatKind, delim: Delim, columns: Vec<Column>) {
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
                for entry in &mut seen[base..base + 3] {
                    if let Some(col) = entry.take() {
                        slots[col] = IGNORE;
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
            let rate = self.options.assumed_rate_or_default_hz();
            self.warnings.push(
                Kind::Timing,
                format!("line {line}: no time column; times synthesised at an assumed {rate} Hz"),
            );
        }
        self.mode = Mode::Csv(Box::new(state));
    }

    pub(super) fn check_option_conflicts(&mut self, units: &PendingUnits) {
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

    pub(super) fn scales_if_known(state: &CsvState) -> Option<Scales> {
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

    // The hot loop (millions of rows a second), indexing guarded by construction: `vals` has a
    // place per value slot (`state.slots` holds only `slot_of` values 0..10 or `IGNORE`, which
    // is skipped); `pos ≤ line.len()` (the start, or one past a delimiter found before the end)
    // and `end` is a delimiter position or `line.len()`, so `line[pos..]`, `line[pos..end]` and
    // `rest[n]` (after `n < rest.len()`) are in bounds.
    #[expect(
        clippy::indexing_slicing,
        reason = "every index is in bounds by construction"
    )]
    pub(super) fn csv_row(&mut self, line: &[u8], truncated: bool) {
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
            // A row written with another delimiter than the header's (mixed delimiters).
            let other = [b',', b';', b'\t']
                .into_iter()
                .filter(|&d| Delim::Byte(d) != delim)
                .find(|&d| {
                    let n = memchr::memchr_iter(d, line).count();
                    n >= 1 && n + 1 >= state.header_fields
                });
            self.warnings.push_with(kind, || match other {
                Some(d) => format!(
                    "line {line_no}: not a data row, skipped: its fields are separated by {} \
                     where the header's are by {}: \"{text}\"",
                    delim_name(Delim::Byte(d)),
                    delim_name(delim)
                ),
                None => format!("line {line_no}: not a data row, skipped: \"{text}\""),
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
                    if time_raw.total_cmp(&prev).is_eq() {
                        format!("line {line_no}: time {time_raw} repeats the previous row's")
                    } else {
                        format!("line {line_no}: time goes backwards ({time_raw} after {prev})")
                    }
                });
            }
            state.last_raw_time = Some(time_raw);
        }
        state.rows += 1;
        self.understood += 1;
        if let Some(sc) = state.scales {
            self.out.push(scale_sample(
                sample,
                sc,
                !state.has_time,
                self.options.assumed_rate_or_default_hz(),
            ));
        } else {
            state.raw.push(sample);
            let infer_rows = if self.options.live {
                crate::formats::LIVE_INFER_ROWS
            } else {
                INFER_ROWS
            };
            if state.raw.len() >= infer_rows {
                self.resolve_units();
            }
        }
    }

    /// Decide the units still unknown from the buffered rows, then release them.
    pub(super) fn resolve_units(&mut self) {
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
                .array_windows()
                .map(|[a, b]| b.time_secs - a.time_secs)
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
        let rate = self.options.assumed_rate_or_default_hz();
        self.out.extend(
            state
                .raw
                .drain(..)
                .map(|s| scale_sample(s, sc, synth, rate)),
        );
    }
}

/// A delimiter as messages name it.
fn delim_name(delim: Delim) -> &'static str {
    match delim {
        Delim::Byte(b',') => "','",
        Delim::Byte(b';') => "';'",
        Delim::Byte(b'\t') => "tabs",
        Delim::Byte(_) => "another byte",
        Delim::Whitespace => "spaces",
    }
}
