//! x-IMU3 ASCII data messages (x-io's x-IMU3 user manual, "Communication protocol"): one
//! message per line, comma separated; the first value is a single uppercase letter naming the
//! message, the second the timestamp in microseconds, then the message's arguments:
//!
//! | id | arguments | used as |
//! |----|-----------|---------|
//! | `I` | gyroscope x, y, z (deg/s), accelerometer x, y, z (g) | sample: gyro, accel |
//! | `M` | magnetometer x, y, z (a.u.: 1 = the field during calibration, about 50 µT) | sample: mag |
//! | `Q` | quaternion w, x, y, z | device orientation |
//! | `R` | rotation matrix xx, xy, xz, yx, yy, yz, zx, zy, zz | device orientation |
//! | `A` | roll, pitch, yaw (deg) | device orientation |
//! | `L`, `E` | quaternion w, x, y, z, then linear / earth acceleration x, y, z (g) | device orientation |
//! | `U`, `H`, `T`, `B`, `W`, `S` | AHRS status, high-g accelerometer, temperature, battery, RSSI, serial accessory | read, not used |
//! | `N`, `F` | notification, error text | not data: left for the console |
//!
//! The x-IMU3 sends `I` and `M` at their own rates (400 Hz and 20 Hz by default). A magnetometer
//! reading joins the next inertial message's sample (each reading once, never held); a second
//! `M` before any `I` (a magnetometer-only stream) becomes a sample of its own. Times are the
//! device's timestamps in seconds. The magnetometer stays in a.u. (unscaled) unless
//! [`crate::formats::ParseOptions::mag_unit`] says otherwise. Binary-mode messages are not
//! read (they show as unknown lines).

use nalgebra::Vector3;

use super::{Delim, LineParser, Mode, parse_slow};
use crate::STANDARD_GRAVITY_M_PER_S2;
use crate::formats::number::leading;
use crate::formats::orientation::{
    DeviceOrientation, OrientationSource, ned_from_nwu_orientation, ximu3_euler_deg_to_ned,
};
use crate::formats::units::{MagUnit, UnitNote, UnitSource};
use crate::formats::warnings::{Kind, snippet};
use crate::formats::{FormatKind, ImuSample, Sensors};

/// State of the x-IMU3 line mode.
#[derive(Debug, Default)]
pub(crate) struct XImu3State {
    /// The last `M` reading `(time_secs, mag)`, waiting for the next `I`.
    pending_mag: Option<(f64, Vector3<f64>)>,
    /// Scale of the magnetometer to µT (1 for a.u.).
    mag_scale: f64,
    messages: u64,
    text_messages: u64,
}

/// Number of arguments (after the timestamp) of the messages with numbers.
fn argument_count(id: u8) -> Option<usize> {
    Some(match id {
        b'I' => 6,
        b'R' => 9,
        b'M' | b'A' | b'H' => 3,
        b'Q' | b'U' | b'B' => 4,
        b'L' | b'E' => 7,
        b'T' => 1,
        b'W' => 2,
        _ => return None,
    })
}

/// The id and timestamp (µs) of an x-IMU3 ASCII message, and the rest after the timestamp.
fn split_head(line: &[u8]) -> Option<(u8, u64, &[u8])> {
    let (&id, rest) = line.split_first()?;
    if !id.is_ascii_uppercase() {
        return None;
    }
    let rest = rest.strip_prefix(b",")?;
    let end = memchr::memchr(b',', rest).unwrap_or(rest.len());
    let ts = rest.get(..end)?;
    if ts.is_empty() || ts.len() > 20 || !ts.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let timestamp = std::str::from_utf8(ts).ok()?.parse::<u64>().ok()?;
    Some((id, timestamp, rest.get(end + 1..).unwrap_or_default()))
}

fn numbers(args: &[u8]) -> Option<Vec<f64>> {
    if args.is_empty() {
        return Some(Vec::new());
    }
    args.split(|b| *b == b',')
        .map(|f| parse_slow(f, Delim::Byte(b',')))
        .collect()
}

/// Whether a line is an x-IMU3 sensor or AHRS message with the right number of numbers (the
/// detection test: text messages alone do not start the mode).
pub(super) fn is_data_message(line: &[u8]) -> bool {
    let Some((id, _, args)) = split_head(line) else {
        return false;
    };
    matches!(id, b'I' | b'M' | b'Q' | b'R' | b'A' | b'L' | b'E')
        && argument_count(id).is_some_and(|n| numbers(args).is_some_and(|v| v.len() == n))
}

impl LineParser {
    pub(super) fn start_ximu3(&mut self) {
        self.note_skipped_text();
        self.format = Some(FormatKind::XImu3Ascii);
        self.sensors = Sensors {
            gyro: true,
            accel: true,
            mag: true,
        };
        self.units.time = Some(UnitNote::new("us", 1e-6, UnitSource::Protocol));
        self.units.gyro = Some(UnitNote::new(
            "deg/s",
            std::f64::consts::PI / 180.0,
            UnitSource::Protocol,
        ));
        self.units.accel = Some(UnitNote::new(
            "g",
            STANDARD_GRAVITY_M_PER_S2,
            UnitSource::Protocol,
        ));
        let mag_scale = if let Some(u) = self.options.mag_unit {
            self.units.mag = Some(UnitNote::new(u.label(), u.to_ut(), UnitSource::Options));
            u.to_ut()
        } else {
            self.units.mag = Some(
                UnitNote::new(MagUnit::Unscaled.label(), 1.0, UnitSource::Protocol).with_note(
                    "x-IMU3 a.u. (1 = the field during calibration, about 50 uT)".into(),
                ),
            );
            let line = self.line_no;
            self.warnings.push(
                Kind::Units,
                format!(
                    "line {line}: x-IMU3 magnetometer in a.u. (1 a.u. = the field during \
                     calibration, about 50 uT): values kept unscaled, not uT"
                ),
            );
            1.0
        };
        self.mode = Mode::XImu3(Box::new(XImu3State {
            mag_scale,
            ..XImu3State::default()
        }));
    }

    pub(super) fn ximu3_line(&mut self, line: &[u8], truncated: bool) {
        let line_no = self.line_no;
        let Mode::XImu3(state) = &mut self.mode else {
            return;
        };
        let line = line.trim_ascii();
        if line.is_empty() {
            return;
        }
        let Some((id, timestamp_us, args)) = split_head(line) else {
            // Command responses (`{"…":…}`) and any other text: for the console.
            return;
        };
        if matches!(id, b'N' | b'F') {
            state.text_messages += 1;
            return;
        }
        if id == b'S' {
            // Serial accessory data: read, not used.
            state.messages += 1;
            self.understood += 1;
            return;
        }
        let need = argument_count(id);
        let values = numbers(args);
        let (Some(need), Some(v)) = (need, values) else {
            let text = snippet(line, 60);
            self.warnings.push_with(Kind::TextLine, || {
                format!("line {line_no}: not an x-IMU3 data message: \"{text}\"; skipped")
            });
            return;
        };
        // The battery message has 3 arguments in the manual's table and 4 in its text.
        let count_ok = v.len() == need || (id == b'B' && (3..=4).contains(&v.len()));
        if !count_ok || v.iter().any(|x| !x.is_finite()) {
            let (n, c) = (v.len(), char::from(id));
            let kind = if truncated {
                Kind::Truncated
            } else if count_ok {
                Kind::NonFinite
            } else {
                Kind::ColumnCount
            };
            self.warnings.push_with(kind, || {
                format!(
                    "line {line_no}: x-IMU3 {c} message needs {need} numbers after the \
                     timestamp, found {n} (or NaN/inf); skipped"
                )
            });
            return;
        }
        state.messages += 1;
        self.understood += 1;
        // Microseconds to seconds; exact for timestamps below 2^53 µs (285 years).
        let time_secs = timestamp_us as f64 * 1e-6;
        let deg = std::f64::consts::PI / 180.0;
        let orientation = |q, source| DeviceOrientation {
            time_secs,
            earth_from_body: q,
            source,
        };
        match id {
            // Each message's argument count was checked above; `leading` takes them without
            // indexing.
            b'I' => {
                let Some([gx, gy, gz, ax, ay, az]) = leading::<6>(&v) else {
                    return;
                };
                let mag = state.pending_mag.take().map(|(_, m)| m);
                self.out.push(ImuSample {
                    time_secs,
                    gyro_rad_per_s: Some(Vector3::new(gx, gy, gz) * deg),
                    accel_m_per_s2: Some(Vector3::new(ax, ay, az) * STANDARD_GRAVITY_M_PER_S2),
                    mag_ut: mag,
                });
            }
            b'M' => {
                let Some([mx, my, mz]) = leading::<3>(&v) else {
                    return;
                };
                if let Some((t, m)) = state.pending_mag.take() {
                    self.out.push(ImuSample::mag_only(t, m));
                }
                state.pending_mag = Some((time_secs, Vector3::new(mx, my, mz) * state.mag_scale));
            }
            b'Q' | b'L' | b'E' => {
                if let Some(wxyz) = leading::<4>(&v)
                    && let Ok((q, _)) = crate::rotation::convert::normalised_quat_from_wxyz(wxyz)
                {
                    self.orientations.push(orientation(
                        ned_from_nwu_orientation(&q),
                        OrientationSource::XImu3Quaternion,
                    ));
                }
            }
            b'R' => {
                let Some([xx, xy, xz, yx, yy, yz, zx, zy, zz]) = leading::<9>(&v) else {
                    return;
                };
                let m = [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]];
                // Printed to 4 decimals: orthogonal to about 1e-4 only.
                if let Ok(q) = crate::rotation::checked_quat_from_matrix(&m, 1e-2) {
                    self.orientations.push(orientation(
                        ned_from_nwu_orientation(&q),
                        OrientationSource::XImu3RotationMatrix,
                    ));
                }
            }
            b'A' => {
                if let Some([roll, pitch, yaw]) = leading::<3>(&v) {
                    self.orientations.push(orientation(
                        ximu3_euler_deg_to_ned(roll, pitch, yaw),
                        OrientationSource::XImu3Euler,
                    ));
                }
            }
            // U, H, T, B, W: status and other sensors, read but not used.
            _ => {}
        }
    }

    /// End of input: the last magnetometer reading becomes a sample of its own.
    pub(super) fn finish_ximu3(&mut self) {
        let Mode::XImu3(state) = &mut self.mode else {
            return;
        };
        if let Some((t, m)) = state.pending_mag.take() {
            self.out.push(ImuSample::mag_only(t, m));
        }
        let (n, t) = (state.messages, state.text_messages);
        self.warnings.push(
            Kind::Format,
            format!("{n} x-IMU3 data messages read; {t} notification/error messages"),
        );
    }
}
