//! The live pipeline: bytes in any chunking → core's [`StreamParser`] (format auto-detected)
//! → samples in a bounded history, fused orientation (the filters of the app's
//! [`FilterChoice`], imulab's own filter by default, the calibration in force applied to the
//! magnetometer; the ghost filters' orientations and a bounded [`TracePoint`] history for the
//! plots), the live calibration buffer (core [`LiveBuffer`]) and a bounded console of the
//! lines the parser does not use (and of the protocol's lines it used that a user wants to
//! see, such as the `Cal1:`/`Cal2:` echo, marked as used).
//!
//! # Timing
//! Samples without timestamps (`Raw:` lines, a CSV without a time column) are timed at the
//! rate they arrive at, measured robustly over seconds (`pipeline/rate.rs`), unless a
//! rate is fixed ([`PipelineOptions::assumed_rate_hz`]: the simulator's, `imulab record
//! --rate-hz`).
//!
//! # Which orientation is shown
//! - Sensor streams (`MotionCal`, CSV, x-IMU3 `I`/`M` only): the fusion of the samples by the
//!   primary filter of the [`FilterChoice`].
//! - Devices that report their own orientation (x-IMU3 `Q`/`R`/`A`/`L`/`E`, Adafruit
//!   `Orientation:`/`Quaternion:` lines; core's [`DeviceOrientation`], `earth_from_body` NED):
//!   **the device's orientation wins**, shown as it is, never fused. It is used while one has
//!   arrived within the last [`DEVICE_ORIENTATION_HOLD_SECS`] of the app's clock; when they stop,
//!   the fusion takes over again. Sensor samples of a mixed stream still go to the history, the
//!   calibration buffer and the recorder, and the fusion keeps running on them (not shown).
//! - Orientation-only devices give no samples: the history stays empty and the orientation is
//!   the device's alone.
//! - x-IMU3 orientations are re-expressed in NED from the earth frame the device is set to
//!   ([`PipelineOptions::ximu3_earth_frame`], the device's "AHRS axes convention", NWU by
//!   default; it is not in the data stream, so the user says it in the Connect menu).
//!   [`LivePipeline::new_orientations`] holds every device orientation of the latest feed (the
//!   recorder keeps them).
//!
//! # Faults
//! Partial lines wait for their end (the console keeps at most [`PARTIAL_LINE_MAX_BYTES`] of
//! one, the parser its own cap); garbage and any line the parser does not use go to the console;
//! a parser that found no format in [`RESTART_DETECTION_AFTER_LINES`] lines, or gave up, is
//! restarted, so a stream that becomes readable (the baud rate fixed) is picked up. The latest
//! [`BAUD_WINDOW_BYTES`] raw bytes are kept for [`LivePipeline::baud_diagnosis`].

// Bytes from any device reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

mod baud;
mod console;
mod device_orientation;
mod plots;
mod rate;

use std::collections::VecDeque;

use imulab_core::calibration::{LiveBuffer, LiveOptions, MagCalibration};
use imulab_core::filter::EarthFrame;
use imulab_core::formats::{DeviceOrientation, FormatKind, ImuSample, ParseOptions, StreamParser};
use nalgebra::{UnitQuaternion, Vector3};

use super::overview::DecimatedTrace;
use crate::orientation::{FilterBank, FilterChoice, TracePoint};
pub use baud::{BAUD_MIN_BYTES_WITHOUT_DATA, BAUD_WINDOW_BYTES};
pub use console::{
    CONSOLE_LINE_MAX_CHARS, ConsoleLine, PARTIAL_LINE_MAX_BYTES, RESTART_DETECTION_AFTER_LINES,
    USED_SEND_CAL_ECHO,
};
pub use device_orientation::{DEVICE_ORIENTATION_HOLD_SECS, ShownOrientation};

/// Points kept at full resolution for the filter plots (differences, internal state): 60 s at
/// 1 kHz (the default of [`PipelineOptions::trace_points`]; older points are in the decimated
/// [`LivePipeline::overview`]).
pub const TRACE_MAX_POINTS: usize = 60_000;

/// Hard cap on the history, samples (10 minutes at 1 kHz).
pub const HISTORY_MAX_SAMPLES: usize = 600_000;

/// The console line that says `Raw:` lines are read as calibrated SI values.
pub const RAW_SI_NOTE: &str = "These Raw: lines have decimals, as Adafruit_AHRS's \
    calibrated_orientation prints them: read as calibrated m/s², °/s and µT, not as MotionCal's \
    integer counts.";

/// Window of the measured arrival rate, seconds.
const RATE_WINDOW_SECS: f64 = 2.0;

/// Options of a [`LivePipeline`], each with its unit and default.
#[derive(Clone, Debug, PartialEq)]
pub struct PipelineOptions {
    /// Rate of the samples of protocols without timestamps (`MotionCal` lines, a CSV without
    /// a time column), Hz: they are timed at it. Default `None`: measured from their arrival
    /// (the median of seconds-long windows, see `pipeline/rate.rs`; 100 Hz until measured).
    pub assumed_rate_hz: Option<f64>,
    /// History length, seconds of the stream (measured rate, else the assumed rate, else
    /// 100 Hz), capped at [`HISTORY_MAX_SAMPLES`]. Default 600 (10 minutes).
    pub history_secs: f64,
    /// Console lines kept. Default 500.
    pub console_lines: usize,
    /// Full-resolution plot points kept (older ones are in the decimated overview), at least
    /// 1. Default [`TRACE_MAX_POINTS`].
    pub trace_points: usize,
    /// Refit the live calibration after this many new magnetometer readings (at most once per
    /// [`LivePipeline::feed`]). Default 100.
    pub refit_every_mag_samples: usize,
    /// Apply the live calibration (once one is accepted) to the magnetometer the orientation
    /// filter sees; a fixed calibration set with [`LivePipeline::set_fixed_calibration`] wins.
    /// Default `true`.
    pub apply_live_calibration: bool,
    /// The live calibration buffer's options. Default core's [`LiveOptions::default`].
    pub buffer: LiveOptions,
    /// The earth frame an x-IMU3 reports its orientation in (its "AHRS axes convention"
    /// setting). Default NWU, the device's default.
    pub ximu3_earth_frame: EarthFrame,
}

impl Default for PipelineOptions {
    fn default() -> Self {
        Self {
            assumed_rate_hz: None,
            history_secs: 600.0,
            console_lines: 500,
            trace_points: TRACE_MAX_POINTS,
            refit_every_mag_samples: 100,
            apply_live_calibration: true,
            buffer: LiveOptions::default(),
            ximu3_earth_frame: EarthFrame::Nwu,
        }
    }
}

/// One live sample with the orientation shown after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveSample {
    /// The sample as parsed (SI, body frame; the magnetometer raw, µT).
    pub sample: ImuSample,
    /// Orientation after this sample, `earth_from_body` (NED): fused, or the device's own when
    /// it reports one (see the module docs).
    pub earth_from_body: UnitQuaternion<f64>,
}

/// The live pipeline (see the module docs). Never panics on any bytes.
pub struct LivePipeline {
    options: PipelineOptions,
    parser: StreamParser,
    /// Lines fed to the current parser (for the detection restart).
    parser_lines: u64,
    /// The line being received, for the console (capped).
    partial: Vec<u8>,
    partial_overflow: bool,
    line_no: u64,
    history: VecDeque<LiveSample>,
    console: VecDeque<ConsoleLine>,
    unknown_lines: u64,
    filters: FilterBank,
    trace: VecDeque<TracePoint>,
    /// The whole run's plot points, decimated (bounded).
    overview: DecimatedTrace,
    buffer: LiveBuffer,
    buffer_generation: u64,
    mag_since_refit: usize,
    fixed_calibration: Option<MagCalibration>,
    samples_total: u64,
    /// `(now_secs, samples_total, orientations_total)` over the last [`RATE_WINDOW_SECS`].
    arrivals: VecDeque<(f64, u64, u64)>,
    /// Times samples without timestamps by their arrival rate.
    clock: rate::ArrivalClock,
    /// The latest device orientation and the app time it arrived.
    device_orientation: Option<(DeviceOrientation, f64)>,
    orientations_total: u64,
    /// Device orientations of the latest feed, in order.
    new_orientations: Vec<DeviceOrientation>,
    /// App time of the latest feed, seconds.
    now_secs: f64,
    /// The latest raw bytes (baud diagnosis).
    recent_bytes: VecDeque<u8>,
    /// Bytes since the last line the parser understood.
    bytes_since_understood: u64,
    /// The console said that the `Raw:` lines are read as calibrated SI values.
    raw_si_noted: bool,
}

impl LivePipeline {
    /// An empty pipeline.
    pub fn new(options: PipelineOptions) -> Self {
        let buffer = LiveBuffer::new(options.buffer);
        Self {
            parser: new_parser(options.assumed_rate_hz),
            parser_lines: 0,
            partial: Vec::new(),
            partial_overflow: false,
            line_no: 0,
            history: VecDeque::new(),
            console: VecDeque::new(),
            unknown_lines: 0,
            filters: FilterBank::new(&FilterChoice::default()),
            trace: VecDeque::new(),
            overview: DecimatedTrace::default(),
            buffer,
            buffer_generation: 0,
            mag_since_refit: 0,
            fixed_calibration: None,
            samples_total: 0,
            arrivals: VecDeque::new(),
            clock: rate::ArrivalClock::default(),
            device_orientation: None,
            orientations_total: 0,
            new_orientations: Vec::new(),
            now_secs: 0.0,
            recent_bytes: VecDeque::with_capacity(BAUD_WINDOW_BYTES),
            bytes_since_understood: 0,
            raw_si_noted: false,
            options,
        }
    }

    /// Feed bytes that arrived at `now_secs` (the app's clock, seconds). Work is linear in
    /// the bytes plus at most one calibration refit. Returns the number of new samples.
    pub fn feed(&mut self, bytes: &[u8], now_secs: f64) -> usize {
        if now_secs.is_finite() {
            self.now_secs = now_secs;
        }
        self.note_raw_bytes(bytes);
        self.new_orientations.clear();
        let before = self.samples_total;
        let mut rest = bytes;
        while !rest.is_empty() {
            let (piece, after, complete) = match rest
                .iter()
                .position(|b| *b == b'\n')
                .and_then(|i| rest.split_at_checked(i + 1))
            {
                Some((piece, after)) => (piece, after, true),
                None => (rest, &[][..], false),
            };
            rest = after;
            let understood_before = self.parser.lines_understood();
            self.parser.feed(piece);
            self.keep_partial_line(piece);
            let understood = complete && self.parser.lines_understood() > understood_before;
            if understood {
                self.bytes_since_understood = 0;
            } else {
                self.bytes_since_understood += piece.len() as u64;
            }
            if complete {
                // Taken line by line, so samples and device orientations keep their order.
                self.take_parsed();
                self.end_line(understood);
                self.note_raw_si();
            }
        }
        self.take_parsed();
        self.maybe_refit();
        self.note_arrivals(now_secs);
        // The cap follows the measured rate, which has just changed.
        let cap = self.history_cap();
        while self.history.len() > cap {
            self.history.pop_front();
        }
        usize::try_from(self.samples_total - before).unwrap_or(usize::MAX)
    }

    /// Say once in the console that the `Raw:` lines are read as calibrated SI values.
    fn note_raw_si(&mut self) {
        if self.raw_si_noted || !self.parser.raw_lines_are_si() {
            return;
        }
        self.raw_si_noted = true;
        self.push_console(ConsoleLine {
            line_no: self.line_no,
            text: RAW_SI_NOTE.to_owned(),
            used: Some("imulab"),
        });
    }

    /// Whether the `Raw:` lines are read as calibrated SI values (m/s², °/s, µT) rather than
    /// `MotionCal`'s counts (see core's [`StreamParser::raw_lines_are_si`]).
    pub fn raw_lines_are_si(&self) -> bool {
        self.parser.raw_lines_are_si()
    }

    /// Move the parser's samples and device orientations into the pipeline.
    fn take_parsed(&mut self) {
        self.take_device_orientations();
        for sample in self.parser.take_samples() {
            self.push_sample(sample);
        }
    }

    fn push_sample(&mut self, mut sample: ImuSample) {
        if self.options.assumed_rate_hz.is_none() && self.parser.has_timestamps() == Some(false) {
            sample.time_secs = self
                .clock
                .next_time_secs(imulab_core::formats::DEFAULT_ASSUMED_RATE_HZ);
        }
        if let Some(m) = sample.mag_ut
            && self.buffer.push(m)
        {
            self.mag_since_refit += 1;
            self.buffer_generation = self.buffer_generation.wrapping_add(1);
        }
        // As `calibration_in_force`, on the fields (the filters are borrowed mutably).
        let cal = self.fixed_calibration.as_ref().or_else(|| {
            if self.options.apply_live_calibration {
                self.buffer.calibration()
            } else {
                None
            }
        });
        self.filters.update(&sample, cal);
        let earth_from_body = self
            .fresh_device_orientation()
            .map_or_else(|| self.filters.primary(), |o| o.earth_from_body);
        let point = self.filters.trace_point(sample.time_secs, &earth_from_body);
        self.overview.push(point);
        self.trace.push_back(point);
        while self.trace.len() > self.options.trace_points.max(1) {
            self.trace.pop_front();
        }
        let cap = self.history_cap();
        let len = self.history.len();
        if len == self.history.capacity() {
            // Grow by doubling, but not past the cap (plus 1/32 for a measured rate that
            // wobbles): `VecDeque`'s own doubling takes a 600,000-sample ring to 1,048,576
            // slots, 142 MB at 1 kHz instead of 82 MB (RELIABILITY.md, "Soak").
            let most = (cap + cap / 32).max(len + 1);
            self.history.reserve_exact(len.max(1024).min(most - len));
        }
        self.history.push_back(LiveSample {
            sample,
            earth_from_body,
        });
        while self.history.len() > cap {
            self.history.pop_front();
        }
        self.samples_total += 1;
    }

    fn maybe_refit(&mut self) {
        if self.mag_since_refit >= self.options.refit_every_mag_samples.max(1) {
            self.mag_since_refit = 0;
            // Too few or degenerate readings are normal early on; the next refit tries again.
            let _ = self.buffer.refit();
        }
    }

    fn note_arrivals(&mut self, now_secs: f64) {
        if !now_secs.is_finite() {
            return;
        }
        self.clock.note(now_secs, self.samples_total);
        self.arrivals
            .push_back((now_secs, self.samples_total, self.orientations_total));
        while self
            .arrivals
            .front()
            .is_some_and(|(t, _, _)| now_secs - t > RATE_WINDOW_SECS)
        {
            self.arrivals.pop_front();
        }
        // Bounded even if the clock stands still.
        while self.arrivals.len() > 4096 {
            self.arrivals.pop_front();
        }
    }

    /// The newest `n` samples of the history (fewer if it holds fewer), oldest first: e.g. the
    /// ones a [`Self::feed`] just added.
    pub fn newest(&self, n: usize) -> impl Iterator<Item = &LiveSample> {
        self.history
            .iter()
            .skip(self.history.len().saturating_sub(n))
    }

    /// The options the pipeline runs with.
    pub fn options(&self) -> &PipelineOptions {
        &self.options
    }

    /// The history cap now, samples.
    pub fn history_cap(&self) -> usize {
        let rate = self
            .measured_rate_hz()
            .or(self.options.assumed_rate_hz)
            .filter(|r| r.is_finite() && *r > 0.0)
            .unwrap_or(100.0);
        let secs = if self.options.history_secs.is_finite() {
            self.options.history_secs.max(1.0)
        } else {
            600.0
        };
        // In range by the clamp; truncation is intended.
        (rate * secs).clamp(100.0, HISTORY_MAX_SAMPLES as f64) as usize
    }

    /// The samples kept, oldest first.
    pub fn history(&self) -> &VecDeque<LiveSample> {
        &self.history
    }

    /// The latest sample with its orientation.
    pub fn latest(&self) -> Option<&LiveSample> {
        self.history.back()
    }

    /// The orientation shown now, `earth_from_body` (NED): the device's own while it sends one
    /// (see the module docs), else the latest fused one; identity before anything arrived.
    pub fn earth_from_body(&self) -> UnitQuaternion<f64> {
        if let Some(o) = self.fresh_device_orientation() {
            return o.earth_from_body;
        }
        self.latest()
            .map(|s| s.earth_from_body)
            .or_else(|| self.device_orientation.map(|(o, _)| o.earth_from_body))
            .unwrap_or_else(UnitQuaternion::identity)
    }

    /// The latest magnetometer reading within the last 1000 samples, µT (raw).
    pub fn latest_mag_ut(&self) -> Option<Vector3<f64>> {
        self.history
            .iter()
            .rev()
            .take(1000)
            .find_map(|s| s.sample.mag_ut)
    }

    /// Samples parsed since connecting.
    pub fn samples_total(&self) -> u64 {
        self.samples_total
    }

    /// Arrival rate over the last seconds of the app's clock, Hz (`None` until 0.5 s of it).
    pub fn measured_rate_hz(&self) -> Option<f64> {
        let (t0, n0, _) = *self.arrivals.front()?;
        let (t1, n1, _) = *self.arrivals.back()?;
        let dt = t1 - t0;
        (dt >= 0.5).then(|| (n1 - n0) as f64 / dt)
    }

    /// The rate samples without timestamps are timed at, Hz: the fixed
    /// [`PipelineOptions::assumed_rate_hz`], else the rate measured from their arrival
    /// (`pipeline/rate.rs`), else 100 Hz. `None` for a stream with its own timestamps.
    pub fn timing_rate_hz(&self) -> Option<f64> {
        if self.parser.has_timestamps() != Some(false) {
            return None;
        }
        Some(
            self.options
                .assumed_rate_hz
                .or_else(|| self.clock.rate_hz())
                .unwrap_or(imulab_core::formats::DEFAULT_ASSUMED_RATE_HZ),
        )
    }

    /// The detected format, once known.
    pub fn format(&self) -> Option<FormatKind> {
        self.parser.format()
    }

    /// The live calibration buffer.
    pub fn buffer(&self) -> &LiveBuffer {
        &self.buffer
    }

    /// Changes whenever the buffer's readings may have changed (for re-uploading the cloud).
    pub fn buffer_generation(&self) -> u64 {
        self.buffer_generation
    }

    /// The calibration the live buffer accepted, if any.
    pub fn live_calibration(&self) -> Option<&MagCalibration> {
        self.buffer.calibration()
    }

    /// Use `calibration` for the magnetometer the filter sees (`None`: back to the live one,
    /// if [`PipelineOptions::apply_live_calibration`]).
    pub fn set_fixed_calibration(&mut self, calibration: Option<MagCalibration>) {
        self.fixed_calibration = calibration;
    }

    /// The calibration applied to the magnetometer now: the fixed one, else the live one
    /// (when applied), else none.
    pub fn calibration_in_force(&self) -> Option<&MagCalibration> {
        self.fixed_calibration.as_ref().or_else(|| {
            if self.options.apply_live_calibration {
                self.buffer.calibration()
            } else {
                None
            }
        })
    }

    /// Calibrate the gyro and accelerometer the filters see (`None`: raw readings); the
    /// history keeps the raw samples.
    pub fn set_imu_correction(
        &mut self,
        correction: Option<imulab_core::calibration::imu::ImuCorrection>,
    ) {
        self.filters.set_imu_correction(correction);
    }

    /// The primary filter's current gyro-bias estimate, rad/s, body frame (zero when it has
    /// none).
    pub fn gyro_bias_estimate_rad_per_s(&self) -> Vector3<f64> {
        self.filters
            .internals()
            .first()
            .and_then(|i| i.gyro_bias_rad_per_s)
            .unwrap_or_else(Vector3::zeros)
    }

    /// Run the filters of `choice`: a filter whose name and 6D/9D are unchanged keeps its
    /// state and takes the new parameters in place (live editing); others start anew.
    pub fn set_filters(&mut self, choice: &FilterChoice) {
        if self.filters.slots() != choice.slots() {
            self.filters.apply(choice);
        }
    }

    /// The filters running (parameters, internals, notes).
    pub fn filters(&self) -> &FilterBank {
        &self.filters
    }

    /// The ghost filters' latest orientations (`earth_from_body` NED), none before a sample.
    pub fn ghosts(&self) -> Vec<UnitQuaternion<f64>> {
        if self.history.is_empty() {
            return Vec::new();
        }
        self.filters.orientations().into_iter().skip(1).collect()
    }
}

fn new_parser(assumed_rate_hz: Option<f64>) -> StreamParser {
    StreamParser::new(ParseOptions {
        assumed_rate_hz,
        live: true,
        ..ParseOptions::default()
    })
}

/// How many times `byte` occurs in `bytes`.
#[cfg(test)]
pub(crate) fn count_byte(bytes: &[u8], byte: u8) -> usize {
    bytes.iter().fold(0, |n, b| n + usize::from(*b == byte))
}

#[cfg(test)]
mod tests {
    use super::*;

    const RAW: &str = "Raw:0,0,8192,0,0,0,200,0,-450\n";

    #[test]
    fn raw_lines_in_any_chunking_give_samples() {
        let text = RAW.repeat(50);
        for chunk in [1, 3, 7, 64, 10_000] {
            let mut p = LivePipeline::new(PipelineOptions::default());
            for (i, c) in text.as_bytes().chunks(chunk).enumerate() {
                p.feed(c, i as f64 * 0.01);
            }
            // The parser holds the last Raw: line back in case its Uni: twin follows.
            assert_eq!(p.samples_total(), 49, "chunk {chunk}");
            assert_eq!(p.unknown_lines(), 0);
            let q = p.earth_from_body();
            assert!((q.quaternion().norm() - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn garbage_and_text_go_to_the_console_samples_still_parse() {
        let mut p = LivePipeline::new(PipelineOptions::default());
        let mut bytes = Vec::new();
        bytes.extend_from_slice(b"Booting sketch v1.2\r\n");
        bytes.extend_from_slice(RAW.as_bytes());
        bytes.extend_from_slice(&[0xff, 0x00, 0x13, b'x', b'\n']);
        bytes.extend_from_slice(RAW.as_bytes());
        bytes.extend_from_slice(b"Raw:1,2,3\n");
        bytes.extend_from_slice(b"Cal1:0,0,0\n");
        bytes.extend_from_slice(RAW.as_bytes());
        bytes.extend_from_slice(RAW.as_bytes());
        p.feed(&bytes, 0.0);
        assert_eq!(p.samples_total(), 3);
        let texts: Vec<&str> = p.console().iter().map(|l| l.text.as_str()).collect();
        assert_eq!(texts.len(), 4, "{texts:?}");
        assert_eq!(texts[0], "Booting sketch v1.2");
        assert!(texts[1].contains("\\u{0}"), "{texts:?}");
        assert_eq!(texts[2], "Raw:1,2,3");
        assert_eq!(texts[3], "Cal1:0,0,0");
        assert_eq!(p.console()[0].line_no, 1);
    }

    #[test]
    fn console_and_lines_are_bounded() {
        let mut p = LivePipeline::new(PipelineOptions {
            console_lines: 10,
            ..PipelineOptions::default()
        });
        let long = vec![b'a'; 100_000];
        p.feed(&long, 0.0);
        p.feed(b"\n", 0.0);
        for i in 0..100 {
            p.feed(format!("hello {i}\n").as_bytes(), 0.0);
        }
        assert_eq!(p.console().len(), 10);
        assert_eq!(p.unknown_lines(), 101);
        assert!(
            p.console()
                .iter()
                .all(|l| l.text.chars().count() <= CONSOLE_LINE_MAX_CHARS + 1)
        );
        // A stream that starts after a burst of garbage is still detected (parser restart).
        for _ in 0..1000 {
            p.feed(b"%%%% noise\n", 0.0);
        }
        p.feed(RAW.repeat(3).as_bytes(), 0.0);
        assert_eq!(p.format(), Some(FormatKind::MotionCal));
        assert_eq!(p.samples_total(), 2);
    }

    #[test]
    fn csv_header_is_not_console_text_bad_rows_are() {
        let mut p = LivePipeline::new(PipelineOptions::default());
        p.feed(
            b"Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s)\n\
              0,0,0,1\n0.01,0,0,1\nnot,a,row,here\n0.02,0,0,1\n",
            0.0,
        );
        assert_eq!(p.format(), Some(FormatKind::XioCsv));
        assert_eq!(p.samples_total(), 3);
        assert_eq!(p.console().len(), 1);
        assert_eq!(p.console()[0].line_no, 4);
    }
}
