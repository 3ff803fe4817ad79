//! PJRC `MotionCal` / `Adafruit_Sensor_Calibration` serial lines: `Raw:` counts and `Uni:` SI
//! values among other log text; and the Adafruit AHRS viewer lines `Orientation: heading,
//! pitch, roll` (degrees) and `Quaternion: w, x, y, z` (device orientations, see
//! [`crate::formats::orientation`]), alone or mixed with the sensor lines.

use memchr::memmem;
use nalgebra::Vector3;

use super::{Delim, LineParser, Mode, MotionCalState, parse_slow};
use crate::STANDARD_GRAVITY_M_PER_S2;
use crate::formats::number::leading;
use crate::formats::orientation::{
    DeviceOrientation, OrientationSource, adafruit_orientation_deg_to_ned, ned_from_nwu_orientation,
};
use crate::formats::units::{UnitNote, UnitSource};
use crate::formats::warnings::{Kind, snippet};
use crate::formats::{FormatKind, ImuSample, Sensors};

/// Which Adafruit orientation line a line is, and where its numbers start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum OrientationTag {
    /// `Orientation: heading, pitch, roll` (3 numbers, degrees).
    Orientation(usize),
    /// `Quaternion: w, x, y, z` (4 numbers).
    Quaternion(usize),
}

/// The Adafruit orientation tag in a line, if any (anywhere in the line, like `Raw:`).
pub(super) fn orientation_tag(line: &[u8]) -> Option<OrientationTag> {
    const ORIENTATION: &[u8] = b"Orientation:";
    const QUATERNION: &[u8] = b"Quaternion:";
    if let Some(at) = memmem::find(line, QUATERNION) {
        return Some(OrientationTag::Quaternion(at + QUATERNION.len()));
    }
    memmem::find(line, ORIENTATION).map(|at| OrientationTag::Orientation(at + ORIENTATION.len()))
}

/// Numbers separated by commas and/or spaces (the Adafruit examples print both ways).
fn loose_numbers(payload: &[u8]) -> Option<Vec<f64>> {
    payload
        .split(|b| *b == b',' || b.is_ascii_whitespace())
        .filter(|f| !f.is_empty())
        .map(|f| parse_slow(f, Delim::Byte(b',')))
        .collect()
}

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

/// Largest accelerometer magnitude of a `Raw:` line read as calibrated SI values (m/s²): in
/// `MotionCal`'s counts a board at rest reads about 8192, in m/s² about 9.8; 200 m/s² (20 g)
/// separates them with room for motion.
const SI_RAW_MAX_ACCEL: f64 = 200.0;

/// Whether the first `Raw:` line of a stream is calibrated SI values rather than `MotionCal`'s
/// integer counts: `Adafruit_AHRS`'s `examples/calibrated_orientation` labels its line `Raw: `
/// but prints the calibrated readings with 4 decimals, in m/s², °/s and µT. Told by a number
/// with a decimal point and an accelerometer magnitude no count could have at rest.
fn raw_line_is_si(fields: &[&[u8]], accel: Vector3<f64>) -> bool {
    fields.iter().any(|f| f.contains(&b'.')) && accel.norm() < SI_RAW_MAX_ACCEL
}

impl LineParser {
    pub(super) fn start_motioncal(&mut self, format: FormatKind) {
        self.note_skipped_text();
        self.format = Some(format);
        self.sensors = Sensors {
            gyro: true,
            accel: true,
            mag: true,
        };
        let rate = self.options.assumed_rate_or_default_hz();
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
            format!("line {line}: serial lines have no timestamps; times synthesised at an assumed {rate} Hz"),
        );
        self.mode = Mode::MotionCal(MotionCalState::default());
    }

    pub(super) fn motioncal_line(&mut self, line: &[u8], truncated: bool) {
        if !matches!(self.mode, Mode::MotionCal(_)) {
            return;
        }
        let line_no = self.line_no;
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() {
            return;
        }
        if let Some(tag) = orientation_tag(trimmed) {
            self.adafruit_orientation_line(trimmed, tag, truncated);
            return;
        }
        let Mode::MotionCal(state) = &mut self.mode else {
            return;
        };
        let raw_at = memmem::find(trimmed, b"Raw:");
        let uni_at = memmem::find(trimmed, b"Uni:");
        let (is_raw, payload) = match (raw_at, uni_at) {
            (Some(r), _) => (true, trimmed.get(r + 4..).unwrap_or_default()),
            (None, Some(u)) => (false, trimmed.get(u + 4..).unwrap_or_default()),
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
        // Nine fields, checked above.
        let Some([a0, a1, a2, g0, g1, g2, m0, m1, m2]) = leading::<9>(&v) else {
            return;
        };
        if v.iter().any(|x| !x.is_finite()) {
            self.warnings.push_with(Kind::NonFinite, || {
                format!("line {line_no}: {tag} line has NaN/inf; skipped")
            });
            return;
        }
        if is_raw && state.raw_si.is_none() {
            let si = raw_line_is_si(&fields, Vector3::new(a0, a1, a2));
            state.raw_si = Some(si);
            if si {
                self.warnings.push(
                    Kind::Format,
                    format!(
                        "line {line_no}: these Raw: lines are calibrated values with decimals \
                         (as Adafruit_AHRS's calibrated_orientation prints them), not MotionCal's \
                         integer counts: read as m/s^2, deg/s and uT"
                    ),
                );
                self.units.accel = Some(UnitNote::new(
                    "m/s^2 (Raw: with decimals)",
                    1.0,
                    UnitSource::Protocol,
                ));
                self.units.gyro = Some(UnitNote::new(
                    "deg/s (Raw: with decimals)",
                    std::f64::consts::PI / 180.0,
                    UnitSource::Protocol,
                ));
                self.units.mag = Some(UnitNote::new(
                    "uT (Raw: with decimals)",
                    1.0,
                    UnitSource::Protocol,
                ));
            }
        }
        let (accel, gyro, mag) = if is_raw && state.raw_si == Some(true) {
            (
                Vector3::new(a0, a1, a2),
                Vector3::new(g0, g1, g2) * (std::f64::consts::PI / 180.0),
                Vector3::new(m0, m1, m2),
            )
        } else if is_raw {
            (
                Vector3::new(a0, a1, a2)
                    * (STANDARD_GRAVITY_M_PER_S2 / MOTIONCAL_ACCEL_COUNTS_PER_G),
                Vector3::new(g0, g1, g2)
                    * (std::f64::consts::PI / 180.0 / MOTIONCAL_GYRO_COUNTS_PER_DEG_S),
                Vector3::new(m0, m1, m2) / MOTIONCAL_MAG_COUNTS_PER_UT,
            )
        } else {
            (
                Vector3::new(a0, a1, a2),
                Vector3::new(g0, g1, g2),
                Vector3::new(m0, m1, m2),
            )
        };
        let rate = self.options.assumed_rate_or_default_hz();
        self.understood += 1;
        // Sensor lines outrank orientation lines in the reported format.
        self.format = Some(FormatKind::MotionCal);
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
}

impl LineParser {
    /// An Adafruit `Orientation:` or `Quaternion:` line (in the `MotionCal` line mode).
    fn adafruit_orientation_line(&mut self, line: &[u8], tag: OrientationTag, truncated: bool) {
        let line_no = self.line_no;
        let rate = self.options.assumed_rate_or_default_hz();
        let Mode::MotionCal(state) = &mut self.mode else {
            return;
        };
        let (at, need, name) = match tag {
            OrientationTag::Orientation(at) => (at, 3, "Orientation:"),
            OrientationTag::Quaternion(at) => (at, 4, "Quaternion:"),
        };
        let payload = line.get(at..).unwrap_or_default();
        let values = loose_numbers(payload).filter(|v| v.len() == need);
        let Some(v) = values.filter(|v| v.iter().all(|x| x.is_finite())) else {
            let kind = if truncated {
                Kind::Truncated
            } else {
                Kind::ColumnCount
            };
            let text = snippet(line, 60);
            self.warnings.push_with(kind, || {
                format!("line {line_no}: {name} line needs {need} numbers: \"{text}\"; skipped")
            });
            return;
        };
        let (earth_from_body, source) = match tag {
            OrientationTag::Orientation(_) => {
                state.orientation_lines += 1;
                if state.quaternion_seen {
                    // The same filter state as the Quaternion: lines, rounded: read, not used.
                    self.understood += 1;
                    return;
                }
                // Three values, checked above.
                // Printed in this order: heading, pitch, roll.
                let Some([heading, pitch, roll]) = leading::<3>(&v) else {
                    return;
                };
                (
                    adafruit_orientation_deg_to_ned(heading, pitch, roll),
                    OrientationSource::AdafruitOrientation,
                )
            }
            OrientationTag::Quaternion(_) => {
                // Four values, checked above.
                let Some(wxyz) = leading::<4>(&v) else {
                    return;
                };
                let Ok((q, _norm)) = crate::rotation::convert::normalised_quat_from_wxyz(wxyz)
                else {
                    self.warnings.push_with(Kind::BadNumber, || {
                        format!("line {line_no}: Quaternion: of zero length; skipped")
                    });
                    return;
                };
                state.orientation_lines += 1;
                state.quaternion_seen = true;
                (
                    ned_from_nwu_orientation(&q),
                    OrientationSource::AdafruitQuaternion,
                )
            }
        };
        // With sensor lines, the orientation belongs to the latest sample; alone, it has its
        // own clock at the assumed rate.
        let time_secs = if state.raw_lines + state.uni_lines > 0 {
            state.index.saturating_sub(1) as f64 / rate
        } else {
            state.orientation_index as f64 / rate
        };
        state.orientation_index += 1;
        self.understood += 1;
        self.orientations.push(DeviceOrientation {
            time_secs,
            earth_from_body,
            source,
        });
    }
}
