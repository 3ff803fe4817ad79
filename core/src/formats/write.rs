//! Writing recordings in the x-io CSV layout (owned by the simulator work).
//!
//! The layout is the one of x-io's example files and of `../shared/data/`: a header row
//! `Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),
//! Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),
//! Magnetometer Z (uT)`, then one sample a row, `,`-separated, `\n` line ends. Only the columns of
//! sensors that at least one sample carries are written (time always); a sample that lacks a
//! written sensor gets empty fields there.
//!
//! Units: SI inside ([`ImuSample`]) → deg/s, g (`STANDARD_GRAVITY_M_PER_S2` = 9.80665 m/s² per
//! g) and µT in the file.
//!
//! Precision ([`CsvWriteOptions::significant_digits`]): `None` (default) writes the shortest
//! decimal that parses back to exactly the same `f64` *in the file's unit*; reading it back and
//! converting to SI again reproduces the original SI value to within a relative 4.5e-16 (two
//! roundings of the unit factor). `Some(n)` writes `n` significant digits (relative error
//! ≤ 0.5·10^(1−n)), e.g. `Some(7)` for a compact embedded asset. Time is always written with the
//! shortest round-trip decimal. Non-finite values are written as `NaN`, `inf`, `-inf`.

use super::{ImuSample, Sensors, numfmt};
use crate::STANDARD_GRAVITY_M_PER_S2;
use nalgebra::UnitQuaternion;
use std::fmt::Write as _;
use std::io::Write as _;

/// Header of the time column.
pub const TIME_HEADER: &str = "Time (s)";
/// Headers of the gyroscope columns (deg/s).
pub const GYRO_HEADERS: [&str; 3] = [
    "Gyroscope X (deg/s)",
    "Gyroscope Y (deg/s)",
    "Gyroscope Z (deg/s)",
];
/// Headers of the accelerometer columns (g).
pub const ACCEL_HEADERS: [&str; 3] = [
    "Accelerometer X (g)",
    "Accelerometer Y (g)",
    "Accelerometer Z (g)",
];
/// Headers of the magnetometer columns (µT, written `uT`).
pub const MAG_HEADERS: [&str; 3] = [
    "Magnetometer X (uT)",
    "Magnetometer Y (uT)",
    "Magnetometer Z (uT)",
];

/// How numbers are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CsvWriteOptions {
    /// Significant digits of sensor values (1–17). `None` (default): the shortest decimal that
    /// round-trips exactly in the file's unit. See the module docs for the resulting precision.
    pub significant_digits: Option<usize>,
}

/// Which sensors at least one of `samples` carries.
pub fn sensors_present(samples: &[ImuSample]) -> Sensors {
    let mut s = Sensors::default();
    for x in samples {
        s.gyro |= x.gyro_rad_per_s.is_some();
        s.accel |= x.accel_m_per_s2.is_some();
        s.mag |= x.mag_ut.is_some();
    }
    s
}

/// The header row for the given sensors (without the line end).
pub fn xio_header(sensors: Sensors) -> String {
    let mut cols = vec![TIME_HEADER];
    if sensors.gyro {
        cols.extend(GYRO_HEADERS);
    }
    if sensors.accel {
        cols.extend(ACCEL_HEADERS);
    }
    if sensors.mag {
        cols.extend(MAG_HEADERS);
    }
    cols.join(",")
}

/// Append `v` to `out` with the chosen precision.
fn push_number(out: &mut String, v: f64, significant_digits: Option<usize>) {
    // Writing into a String cannot fail; the results are ignored on purpose.
    match significant_digits {
        Some(n) if v.is_finite() && v != 0.0 => {
            let n = n.clamp(1, 17) as i32;
            let magnitude = v.abs().log10().floor() as i32;
            let decimals = (n - 1 - magnitude).max(0) as usize;
            let _ = write!(out, "{v:.decimals$}");
        }
        _ => {
            let _ = write!(out, "{v}");
        }
    }
}

fn push_vector(
    out: &mut String,
    v: Option<nalgebra::Vector3<f64>>,
    scale: f64,
    digits: Option<usize>,
) {
    for i in 0..3 {
        out.push(',');
        if let Some(x) = v.as_ref().and_then(|v| v.get(i)) {
            push_number(out, x * scale, digits);
        }
    }
}

/// One data row (without the line end) for the given column set.
fn push_row(out: &mut String, s: &ImuSample, sensors: Sensors, options: &CsvWriteOptions) {
    let digits = options.significant_digits;
    push_number(out, s.time_secs, None);
    if sensors.gyro {
        push_vector(out, s.gyro_rad_per_s, 180.0 / std::f64::consts::PI, digits);
    }
    if sensors.accel {
        push_vector(
            out,
            s.accel_m_per_s2,
            1.0 / STANDARD_GRAVITY_M_PER_S2,
            digits,
        );
    }
    if sensors.mag {
        push_vector(out, s.mag_ut, 1.0, digits);
    }
}

/// The whole recording as x-io CSV text (header row, one row per sample, `\n` line ends).
pub fn xio_csv_string(samples: &[ImuSample], options: &CsvWriteOptions) -> String {
    let sensors = sensors_present(samples);
    let mut out = String::with_capacity(64 + samples.len() * 120);
    out.push_str(&xio_header(sensors));
    out.push('\n');
    for s in samples {
        push_row(&mut out, s, sensors, options);
        out.push('\n');
    }
    out
}

/// Stream the recording as x-io CSV into `writer` (row by row; memory stays bounded).
pub fn write_xio_csv<W: std::io::Write>(
    writer: &mut W,
    samples: &[ImuSample],
    options: &CsvWriteOptions,
) -> std::io::Result<()> {
    let sensors = sensors_present(samples);
    let mut line = xio_header(sensors);
    line.push('\n');
    writer.write_all(line.as_bytes())?;
    for s in samples {
        line.clear();
        push_row(&mut line, s, sensors, options);
        line.push('\n');
        writer.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Header row of an orientation CSV (`imulab fuse`'s output), without the line end.
pub const ORIENTATION_HEADER: &str = "Time (s),W,X,Y,Z";

/// Decimals of the quaternion components in an orientation CSV: each is within 5·10⁻¹⁰ of
/// the filter's `f64`, the written quaternion's norm within 10⁻⁹ of 1.
pub const ORIENTATION_DECIMALS: usize = 9;

/// Bytes formatted before each hand-over to the writer.
const ORIENTATION_CHUNK_BYTES: usize = 1 << 20;

/// Append one orientation row `time,w,x,y,z\n` to `out`: the time as the shortest decimal that
/// parses back to it (`{}`), the Hamilton quaternion (scalar first) with
/// [`ORIENTATION_DECIMALS`] decimals (`{:.9}`), byte for byte what `format!` writes (see
/// [`super::numfmt`]).
pub fn push_orientation_row(out: &mut Vec<u8>, time_secs: f64, q: &UnitQuaternion<f64>) {
    // nalgebra stores [i, j, k, w]: name the components, never index them.
    let components = [q.w, q.i, q.j, q.k];
    // The whole row on the stack and one copy out (the common case: about a quarter of the
    // instructions of a copy per number); any number `std` must format sends the row to the
    // number-by-number path, which gives the same bytes.
    let mut line = numfmt::Line::new();
    let fast = (|| {
        line.shortest(time_secs)?;
        for c in components {
            line.byte(b',')?;
            line.fixed(c, ORIENTATION_DECIMALS)?;
        }
        line.byte(b'\n')
    })();
    if fast.is_some() {
        out.extend_from_slice(line.as_bytes());
        return;
    }
    numfmt::push_shortest(out, time_secs);
    for c in components {
        out.push(b',');
        numfmt::push_fixed(out, c, ORIENTATION_DECIMALS);
    }
    out.push(b'\n');
}

/// Stream an orientation CSV ([`ORIENTATION_HEADER`], then one [`push_orientation_row`] per
/// pair of `times` and `orientations`, as many rows as the shorter of the two) into `writer`,
/// in chunks of about a megabyte (no allocation per row).
pub fn write_orientation_csv<W: std::io::Write>(
    writer: &mut W,
    times: impl IntoIterator<Item = f64>,
    orientations: &[UnitQuaternion<f64>],
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(ORIENTATION_CHUNK_BYTES + 256);
    buf.extend_from_slice(ORIENTATION_HEADER.as_bytes());
    buf.push(b'\n');
    for (t, q) in times.into_iter().zip(orientations) {
        push_orientation_row(&mut buf, t, q);
        if buf.len() >= ORIENTATION_CHUNK_BYTES {
            writer.write_all(&buf)?;
            buf.clear();
        }
    }
    writer.write_all(&buf)
}

/// Gzip-compress `bytes` (default compression level), e.g. to write a `.csv.gz`.
#[expect(
    clippy::expect_used,
    reason = "writing into a Vec<u8> cannot fail (the only error source would be the sink): \
              the two `expect`s never fire, whatever the bytes"
)]
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut encoder = flate2::write::GzEncoder::new(
        Vec::with_capacity(bytes.len() / 3 + 64),
        flate2::Compression::default(),
    );
    encoder
        .write_all(bytes)
        .expect("gzip into a Vec<u8> cannot fail");
    encoder.finish().expect("gzip into a Vec<u8> cannot fail")
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn orientation_csv_is_what_format_writes() {
        let times: Vec<f64> = (0..3000).map(|k| f64::from(k) * 0.01 - 0.5).collect();
        let qs: Vec<_> = times
            .iter()
            .map(|t| UnitQuaternion::from_scaled_axis(Vector3::new(*t, -0.3 * t, 1.7 * t.sin())))
            .collect();
        let mut expected = String::from("Time (s),W,X,Y,Z\n");
        for (t, q) in times.iter().zip(&qs) {
            let _ = writeln!(expected, "{t},{:.9},{:.9},{:.9},{:.9}", q.w, q.i, q.j, q.k);
        }
        let mut out = Vec::new();
        write_orientation_csv(&mut out, times.iter().copied(), &qs).expect("into a Vec");
        assert_eq!(String::from_utf8(out).expect("utf-8"), expected);
        // The shorter input decides; an empty one gives the header only.
        let mut out = Vec::new();
        write_orientation_csv(&mut out, [0.0, 1.0], &qs).expect("into a Vec");
        assert_eq!(String::from_utf8(out).expect("utf-8").lines().count(), 3);
        let mut out = Vec::new();
        write_orientation_csv(&mut out, [], &qs).expect("into a Vec");
        assert_eq!(out, b"Time (s),W,X,Y,Z\n");
    }

    #[test]
    fn orientation_rows_std_must_format_are_still_what_format_writes() {
        // Times and components off the fast paths (negative, huge, not finite, −0) next to
        // ones on it: each row is written whole by one path or the other, the same bytes.
        let times = [
            0.01,
            -0.0,
            -2.5,
            1e300,
            123_456_789.125,
            f64::NAN,
            5e-324,
            42.0,
        ];
        let components = [
            0.5,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            -1.0,
            1e-10,
            0.999_999_999_5,
            -0.000_000_000_5,
            123_456.789,
        ];
        let mut out = Vec::new();
        let mut expected = String::new();
        for (k, t) in times.into_iter().enumerate() {
            for (j, w) in components.into_iter().enumerate() {
                let (x, y, z) = (
                    components
                        .get((j + k) % components.len())
                        .copied()
                        .unwrap_or(0.0),
                    -0.25,
                    components
                        .get((j * 7 + 3) % components.len())
                        .copied()
                        .unwrap_or(0.0),
                );
                let q = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z));
                push_orientation_row(&mut out, t, &q);
                let _ = writeln!(expected, "{t},{w:.9},{x:.9},{y:.9},{z:.9}");
            }
        }
        assert_eq!(String::from_utf8(out).expect("utf-8"), expected);
    }

    #[test]
    fn numbers_keep_the_significant_digits_asked_for() {
        let written = |v: f64, digits: Option<usize>| {
            let mut out = String::new();
            push_number(&mut out, v, digits);
            out
        };
        assert_eq!(written(123.456, Some(4)), "123.5");
        assert_eq!(written(-0.012_345, Some(3)), "-0.0123");
        assert_eq!(written(98_765.4, Some(3)), "98765");
        assert_eq!(written(9.81, Some(1)), "10");
        assert_eq!(written(0.0, Some(3)), "0");
        assert_eq!(written(0.1, None), "0.1");
    }

    /// A sink that keeps the length of each write.
    #[derive(Default)]
    struct Writes(Vec<usize>);

    impl std::io::Write for Writes {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.push(buf.len());
            Ok(buf.len())
        }

        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn orientation_csv_goes_out_in_megabyte_chunks() {
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, -0.2, 0.3));
        let mut row = Vec::new();
        push_orientation_row(&mut row, 0.01, &q);
        // Small files: one write.
        let mut sink = Writes::default();
        write_orientation_csv(&mut sink, [0.01; 100], &[q; 100]).expect("writes");
        assert_eq!(sink.0, [ORIENTATION_HEADER.len() + 1 + 100 * row.len()]);
        // Past a megabyte: chunks of at least 1 MiB, less than a row over it.
        let rows = 3 * ORIENTATION_CHUNK_BYTES / row.len();
        let mut sink = Writes::default();
        write_orientation_csv(&mut sink, vec![0.01; rows], &vec![q; rows]).expect("writes");
        let (last, full) = sink.0.split_last().expect("writes");
        assert_eq!(full.len(), 2, "{:?}", sink.0);
        assert!(
            full.iter().all(
                |&n| (ORIENTATION_CHUNK_BYTES..ORIENTATION_CHUNK_BYTES + row.len()).contains(&n)
            )
        );
        assert_eq!(
            full.iter().sum::<usize>() + last,
            ORIENTATION_HEADER.len() + 1 + rows * row.len()
        );
    }
}
