//! Headerless `x,y,z` rows: a magnetometer dump of unknown unit.

use nalgebra::Vector3;

use super::{Delim, LineParser, Mode, XyzState, parse_slow, split_fields};
use crate::formats::units::{MagUnit, UnitNote, UnitSource};
use crate::formats::warnings::{Kind, snippet};
use crate::formats::{FormatKind, ImuSample, Sensors};

impl LineParser {
    pub(super) fn start_xyz(&mut self, delim: Delim) {
        self.note_skipped_text();
        self.format = Some(FormatKind::MagXyz);
        self.sensors = Sensors {
            gyro: false,
            accel: false,
            mag: true,
        };
        let rate = self.options.assumed_rate_or_default_hz();
        let line = self.line_no;
        if let Some(u) = self.options.mag_unit {
            self.units.mag = Some(UnitNote::new(u.label(), u.to_ut(), UnitSource::Options));
        } else {
            self.units.mag = Some(
                UnitNote::new(MagUnit::Unscaled.label(), 1.0, UnitSource::Unknown)
                    .with_note("headerless x,y,z: unit unknown, values kept as they are".into()),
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

    pub(super) fn xyz_line(&mut self, line: &[u8], truncated: bool) {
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
        for (i, (v, field)) in values.iter().zip(&fields).enumerate() {
            match v {
                None => {
                    let text = snippet(field, 30);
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
        // Three numbers, checked above.
        let &[Some(x), Some(y), Some(z)] = values.as_slice() else {
            return;
        };
        let v = Vector3::new(x, y, z) * scale;
        let t = state.index as f64 / self.options.assumed_rate_or_default_hz();
        state.index += 1;
        self.understood += 1;
        self.out.push(ImuSample::mag_only(t, v));
    }
}
