//! Recording live samples to the x-io CSV layout (core's writer): the header on line 1, so any
//! CSV reader takes the file as it is. The source and the calibration in force go to the
//! sidecar JSON beside it ([`Recorder::sidecar`], see [`crate::saved_session::Sidecar`]), which
//! the app reads back when it opens the file. Older recordings began with a
//! `# imulab live recording …` comment line; core's parser skips it, so they still open.
//!
//! An orientation-only device (Adafruit AHRS `Quaternion:` lines, an x-IMU3 sending only `Q`
//! messages) gives no samples: its recording is the device's orientations instead, as
//! [`ORIENTATION_HEADER`] rows (`Time (s),W,X,Y,Z`: `earth_from_body` NED, scalar first, the
//! layout of `imulab fuse` and of BROAD's truth files). The loader reads them back with
//! [`OrientationCsvReader`] and replay shows them as the device sent them, not fused.
//! (A stream with samples records the samples; its device orientations are not in the file.)

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use imulab_core::calibration::MagCalibration;

use crate::saved_session::{
    SIDECAR_KIND_ORIENTATIONS, SIDECAR_KIND_RECORDING, Sidecar, StoredCalibration,
};
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use imulab_core::formats::{
    DeviceOrientation, FormatKind, HoldReport, ImuSample, OrientationSource, Recording, Sensors,
    TimeSource, Timing, UnitsReport,
};
use nalgebra::{Quaternion, UnitQuaternion};

/// The header of a recording of device orientations.
pub const ORIENTATION_HEADER: &str = "Time (s),W,X,Y,Z";

/// Most samples one recording keeps (≈ 17 minutes at 1 kHz, ≈ 100 MB); recording stops there
/// and says so.
pub const MAX_RECORDED_SAMPLES: usize = 1_000_000;

/// A running recording (bounded by [`MAX_RECORDED_SAMPLES`]).
#[derive(Debug, Default)]
pub struct Recorder {
    samples: Vec<ImuSample>,
    orientations: Vec<DeviceOrientation>,
    full: bool,
}

impl Recorder {
    /// An empty recording.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add samples; returns `false` once the recording is full (the rest are not kept).
    pub fn extend<'a>(&mut self, samples: impl IntoIterator<Item = &'a ImuSample>) -> bool {
        for s in samples {
            if self.samples.len() >= MAX_RECORDED_SAMPLES {
                self.full = true;
                return false;
            }
            self.samples.push(*s);
        }
        true
    }

    /// Add device orientations (bounded like the samples); returns `false` once full.
    pub fn extend_orientations<'a>(
        &mut self,
        orientations: impl IntoIterator<Item = &'a DeviceOrientation>,
    ) -> bool {
        for o in orientations {
            if self.orientations.len() >= MAX_RECORDED_SAMPLES {
                self.full = true;
                return false;
            }
            self.orientations.push(*o);
        }
        true
    }

    /// Samples recorded, or device orientations for an orientation-only device.
    pub fn len(&self) -> usize {
        if self.samples.is_empty() {
            self.orientations.len()
        } else {
            self.samples.len()
        }
    }

    /// Whether nothing is recorded yet.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty() && self.orientations.is_empty()
    }

    /// The device orientations recorded.
    pub fn orientations(&self) -> &[DeviceOrientation] {
        &self.orientations
    }

    /// Whether the cap was reached.
    pub fn is_full(&self) -> bool {
        self.full
    }

    /// The samples.
    pub fn samples(&self) -> &[ImuSample] {
        &self.samples
    }

    /// The file's bytes: the samples (see [`recording_bytes`]), or for an orientation-only
    /// device its orientations (see [`orientation_recording_bytes`]).
    pub fn to_bytes(&self) -> Vec<u8> {
        if self.records_orientations() {
            orientation_recording_bytes(&self.orientations)
        } else {
            recording_bytes(&self.samples)
        }
    }

    /// Whether the file is the device's orientations (an orientation-only device).
    fn records_orientations(&self) -> bool {
        self.samples.is_empty() && !self.orientations.is_empty()
    }

    /// The sidecar of the file [`Self::to_bytes`] gives, saved as `file`: the source, the
    /// magnetometer calibration in force (the file's magnetometer columns stay raw), and the
    /// protocol and timing rate of `pipeline`.
    pub fn sidecar(
        &self,
        file: &str,
        source: &str,
        calibration: Option<&MagCalibration>,
        pipeline: &super::LivePipeline,
    ) -> Sidecar {
        let kind = if self.records_orientations() {
            SIDECAR_KIND_ORIENTATIONS
        } else {
            SIDECAR_KIND_RECORDING
        };
        let mut sidecar = Sidecar::new(kind, file);
        sidecar.source = Some(source.to_owned());
        sidecar.format = Some(format_label(pipeline.format()).to_owned());
        sidecar.rate_hz = pipeline.timing_rate_hz();
        sidecar.samples = self.len();
        sidecar.calibration = calibration.map(StoredCalibration::from);
        sidecar
    }
}

/// The live protocol's name as a recording's sidecar and `imulab record` state it.
pub fn format_label(format: Option<FormatKind>) -> &'static str {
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

/// The recording of an orientation-only device: [`ORIENTATION_HEADER`], then one row per
/// orientation (time in seconds, `earth_from_body` NED scalar first, `w ≥ 0`; shortest
/// round-trip decimals). Non-finite orientations are left out.
pub fn orientation_recording_bytes(orientations: &[DeviceOrientation]) -> Vec<u8> {
    let mut out = String::from(ORIENTATION_HEADER);
    out.push('\n');
    out.push_str(&orientation_rows(orientations));
    out.into_bytes()
}

/// The rows of [`orientation_recording_bytes`] for `orientations` (each with its line end):
/// what the journal appends as a recording of device orientations grows.
pub fn orientation_rows(orientations: &[DeviceOrientation]) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(orientations.len() * 80);
    for o in orientations {
        let q = imulab_core::rotation::canonical(&o.earth_from_body);
        let q = q.quaternion();
        if o.time_secs.is_finite() && q.coords.iter().all(|c| c.is_finite()) {
            // Writing into a String cannot fail.
            let _ = writeln!(out, "{},{},{},{},{}", o.time_secs, q.w, q.i, q.j, q.k);
        }
    }
    out
}

/// The x-io CSV rows of `samples` for the columns of `sensors` (each with its line end), byte
/// for byte the rows core's writer ([`xio_csv_string`]) gives with the default options: the
/// shortest round-trip decimal of each value in the file's unit (deg/s, g, µT), empty fields
/// for a sensor a sample lacks. What the journal appends as a recording grows.
pub fn xio_rows(samples: &[ImuSample], sensors: Sensors) -> String {
    use std::fmt::Write as _;
    fn push(out: &mut String, v: Option<nalgebra::Vector3<f64>>, scale: f64) {
        match v {
            Some(v) => {
                for c in &v {
                    out.push(',');
                    // Writing into a String cannot fail.
                    let _ = write!(out, "{}", c * scale);
                }
            }
            None => out.push_str(",,,"),
        }
    }
    let mut out = String::with_capacity(samples.len() * 120);
    for s in samples {
        let _ = write!(out, "{}", s.time_secs);
        if sensors.gyro {
            push(&mut out, s.gyro_rad_per_s, 180.0 / std::f64::consts::PI);
        }
        if sensors.accel {
            push(
                &mut out,
                s.accel_m_per_s2,
                1.0 / imulab_core::STANDARD_GRAVITY_M_PER_S2,
            );
        }
        if sensors.mag {
            push(&mut out, s.mag_ut, 1.0);
        }
        out.push('\n');
    }
    out
}

/// Reads a recording of device orientations ([`orientation_recording_bytes`]) incrementally,
/// beside core's parser (which refuses quaternion files as not sensor data): it looks at the
/// first line that is not a `#` note, and keeps reading only when that is
/// [`ORIENTATION_HEADER`]; otherwise it stops at once and costs nothing more. At most
/// [`MAX_RECORDED_SAMPLES`] rows; a row that does not read is skipped and counted.
#[derive(Debug, Default)]
pub struct OrientationCsvReader {
    state: ReaderState,
    line: Vec<u8>,
    rows: Vec<(f64, UnitQuaternion<f64>)>,
    bad_rows: u64,
}

#[derive(Debug, Default, PartialEq, Eq)]
enum ReaderState {
    /// Before the header.
    #[default]
    Looking,
    /// After the header: reading rows.
    Rows,
    /// Not an orientation recording.
    Off,
}

/// Longest line the reader keeps, bytes.
const READER_MAX_LINE_BYTES: usize = 4096;

impl OrientationCsvReader {
    /// A reader before the first byte.
    pub fn new() -> Self {
        Self::default()
    }

    /// Feed the next chunk of the file (any chunking).
    pub fn feed(&mut self, chunk: &[u8]) {
        let mut rest = chunk;
        while self.state != ReaderState::Off && !rest.is_empty() {
            if let Some(i) = rest.iter().position(|b| *b == b'\n') {
                let (line, newline_and_after) = rest.split_at_checked(i).unwrap_or((rest, &[]));
                self.push_bytes(line);
                rest = newline_and_after.get(1..).unwrap_or_default();
                let line = std::mem::take(&mut self.line);
                self.end_line(&line);
            } else {
                self.push_bytes(rest);
                rest = &[];
            }
        }
    }

    fn push_bytes(&mut self, bytes: &[u8]) {
        let room = READER_MAX_LINE_BYTES.saturating_sub(self.line.len());
        self.line
            .extend_from_slice(bytes.get(..room).unwrap_or(bytes));
    }

    fn end_line(&mut self, line: &[u8]) {
        let text = String::from_utf8_lossy(line);
        let text = text.trim();
        match self.state {
            ReaderState::Looking => {
                if text.is_empty() || text.starts_with('#') {
                    return;
                }
                let header: Vec<&str> = text.split(',').map(str::trim).collect();
                let want: Vec<&str> = ORIENTATION_HEADER.split(',').collect();
                self.state = if header == want {
                    ReaderState::Rows
                } else {
                    ReaderState::Off
                };
            }
            ReaderState::Rows => {
                if text.is_empty() || text.starts_with('#') {
                    return;
                }
                if self.rows.len() >= MAX_RECORDED_SAMPLES {
                    self.bad_rows += 1;
                    return;
                }
                match parse_row(text) {
                    Some(row) => self.rows.push(row),
                    None => self.bad_rows += 1,
                }
            }
            ReaderState::Off => {}
        }
    }

    /// The recording, when the input was an orientation recording with at least one row: one
    /// sample per orientation (its time, no sensor readings) and the orientations themselves,
    /// which replay shows (see [`crate::orientation::OrientationJob`]). `None` otherwise.
    pub fn finish(mut self) -> Option<Recording> {
        if !self.line.is_empty() {
            let line = std::mem::take(&mut self.line);
            self.end_line(&line);
        }
        if self.state != ReaderState::Rows || self.rows.is_empty() {
            return None;
        }
        Some(orientation_recording(&self.rows, self.bad_rows))
    }
}

fn parse_row(text: &str) -> Option<(f64, UnitQuaternion<f64>)> {
    let mut v = [0.0; 5];
    let mut fields = text.split(',');
    for x in &mut v {
        *x = fields.next()?.trim().parse::<f64>().ok()?;
    }
    if fields.next().is_some() || v.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let q = Quaternion::new(v[1], v[2], v[3], v[4]);
    let n = q.norm();
    // A unit quaternion printed to any sensible precision.
    if !(0.5..=1.5).contains(&n) {
        return None;
    }
    Some((v[0], UnitQuaternion::from_quaternion(q)))
}

/// A [`Recording`] of device orientations: a sample (time only) per orientation.
fn orientation_recording(rows: &[(f64, UnitQuaternion<f64>)], bad_rows: u64) -> Recording {
    let samples: Vec<ImuSample> = rows
        .iter()
        .map(|(t, _)| ImuSample {
            time_secs: *t,
            gyro_rad_per_s: None,
            accel_m_per_s2: None,
            mag_ut: None,
        })
        .collect();
    let orientations = rows
        .iter()
        .map(|(t, q)| DeviceOrientation {
            time_secs: *t,
            earth_from_body: *q,
            source: OrientationSource::AdafruitQuaternion,
        })
        .collect();
    let mut steps: Vec<f64> = rows
        .array_windows()
        .map(|[a, b]| b.0 - a.0)
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    steps.sort_by(f64::total_cmp);
    let median_dt_secs = steps.get(steps.len() / 2).copied();
    let mut warnings = vec![format!(
        "a recording of device orientations ({} rows, earth_from_body NED): shown as the device \
         sent them, not fused",
        rows.len()
    )];
    if bad_rows > 0 {
        warnings.push(format!(
            "{bad_rows} rows that are not time,w,x,y,z were skipped"
        ));
    }
    Recording {
        format: FormatKind::GenericCsv,
        samples,
        orientations,
        sensors: Sensors::default(),
        units: UnitsReport::default(),
        timing: Timing {
            source: TimeSource::Timestamps,
            rate_hz: median_dt_secs.map(|d| 1.0 / d),
            median_dt_secs,
            dt_jitter_secs: None,
            gaps: 0,
            largest_gap_secs: steps.last().copied(),
            gap_time_secs: 0.0,
            first_gaps: Vec::new(),
            backwards_steps: 0,
            repeated_times: 0,
        },
        sample_and_hold: HoldReport::default(),
        warnings_total: warnings.len() as u64,
        warnings,
        compressed: false,
    }
}

/// The x-io CSV text of `samples` (shortest round-trip decimals), the header on line 1; the
/// magnetometer columns are raw (the calibration in force goes to the sidecar).
pub fn recording_bytes(samples: &[ImuSample]) -> Vec<u8> {
    xio_csv_string(samples, &CsvWriteOptions::default()).into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use imulab_core::formats::{FormatKind, ParseOptions, parse_bytes};

    #[test]
    fn recording_parses_back_to_the_same_samples() {
        let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
            duration_secs: 3.0,
            hard_iron_ut: nalgebra::Vector3::new(10.0, -5.0, 3.0),
            ..imulab_core::sim::SimConfig::default()
        })
        .expect("sim");
        let mut rec = Recorder::new();
        assert!(rec.extend(&out.samples));
        let cal = MagCalibration::identity(49.0);
        let bytes = rec.to_bytes();
        let text = String::from_utf8_lossy(&bytes);
        assert!(
            text.starts_with("Time (s),Gyroscope X (deg/s)"),
            "{text:.200}"
        );
        let pipeline = crate::live::LivePipeline::new(crate::live::PipelineOptions::default());
        let sidecar = rec.sidecar(
            "r.csv",
            "Simulated device (100 Hz, MotionCal Raw:)",
            Some(&cal),
            &pipeline,
        );
        let back_sidecar = Sidecar::from_json(sidecar.to_json().as_bytes()).expect("sidecar");
        assert_eq!(back_sidecar, sidecar);
        assert_eq!(back_sidecar.kind, SIDECAR_KIND_RECORDING);
        assert_eq!(back_sidecar.samples, out.samples.len());
        assert_eq!(
            back_sidecar.calibration,
            Some(StoredCalibration::from(&cal))
        );
        let back = parse_bytes(&bytes, &ParseOptions::default()).expect("parse");
        assert_eq!(back.format, FormatKind::XioCsv);
        assert_eq!(back.samples.len(), out.samples.len());
        for (a, b) in back.samples.iter().zip(&out.samples) {
            assert!((a.time_secs - b.time_secs).abs() < 1e-12);
            let close = |x: Option<nalgebra::Vector3<f64>>, y: Option<nalgebra::Vector3<f64>>| {
                let (x, y) = (x.expect("x"), y.expect("y"));
                (x - y).norm() <= 1e-12 * (1.0 + y.norm())
            };
            assert!(close(a.gyro_rad_per_s, b.gyro_rad_per_s));
            assert!(close(a.accel_m_per_s2, b.accel_m_per_s2));
            assert!(close(a.mag_ut, b.mag_ut));
        }
    }
}
