//! Send Cal, transport-independent: `MotionCal`'s 68-byte calibration packet (core's
//! [`imulab_core::calibration::packet`]) written with [`LiveSource::write`], then confirmed by
//! the device's `Cal1:` / `Cal2:` echo lines, which reach the pipeline's console as lines it
//! does not understand.
//!
//! ## What is sent
//! The GUI sends the calibration in force ([`LivePipeline::calibration_in_force`]): a fixed
//! one when the app set one, else the live fit, once the live buffer has accepted one (µT,
//! as the pipeline's samples). The CLI sends the one in a `calibrate --json` file. The
//! accelerometer and gyroscope offsets are the biases of the gyro and accelerometer
//! calibration the app has applied ([`with_imu_offsets`]; the packet has no room for its
//! scales and misalignments), else zero (as `MotionCal` sends them); the CLI sends zero
//! (`docs/connect.md`, "The calibration packet (Send Cal)"). Each value is
//! rounded to the decimals the usual sketches print in their echo (3 for `Cal1:`, 4 for the
//! soft iron in `Cal2:`; at most 0.0005 µT and 0.00005, far below the sensor noise): the
//! firmware then echoes exactly what it stored, and `MotionCal`'s tolerance
//! (`0.0001 + 0.00003·|sent|`, see [`packet::echo_value_matches`]) can confirm values such as a
//! 1.2345 µT offset, which it never could from a 3-decimal echo of the unrounded value.
//!
//! ## Confirmation
//! - Only echo lines that arrive after a send count (a sketch prints its old calibration
//!   periodically). The packet is resent every [`RESEND_AFTER_SECS`] while not confirmed,
//!   through the whole timeout: a board that resets when the port opens (DTR) misses the
//!   first sends, however long it takes to boot. A device that echoes other values is sent
//!   the packet at most [`MAX_SENDS`] times (a sketch whose periodic echo of the old
//!   calibration arrives first gets another chance), then the mismatch is the answer.
//! - An x-IMU3 reads no `MotionCal` packet: nothing is sent to it, and the reason says so.
//! - [`SendCalState::Confirmed`] as soon as a `Cal1:` and a `Cal2:` seen since the latest send
//!   match the packet within `MotionCal`'s tolerance.
//! - [`SendCalState::NotConfirmed`] when, after the last send, a complete `Cal1:`/`Cal2:` pair
//!   differs (the reason names the first value that differs), when the source disconnects or
//!   cannot send, or when [`SendCalOptions::timeout_secs`] (default
//!   [`DEFAULT_TIMEOUT_SECS`]) pass without a confirming echo. Never a silent success.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use imulab_core::calibration::MagCalibration;
use imulab_core::calibration::packet::{
    self, CalEcho, MotionCalPacket, encode_motioncal_packet, parse_echo_line,
};

use super::{LivePipeline, LiveSource, SourceState};

/// Default time to wait for a confirming echo after the first send, seconds.
pub const DEFAULT_TIMEOUT_SECS: f64 = 5.0;

/// Resend the packet when this long has passed since the last send without confirmation,
/// seconds.
pub const RESEND_AFTER_SECS: f64 = 1.0;

/// Most times the packet is sent to a device that echoes other values.
pub const MAX_SENDS: u32 = 3;

/// Why Send Cal sends nothing to an x-IMU3.
pub const XIMU3_NO_PACKET: &str = "an x-IMU3 does not read MotionCal's calibration packet (it \
    has no Cal1:/Cal2: echo): nothing sent; set its magnetometer calibration with x-io's x-IMU3 \
    software";

/// Options of a [`SendCal`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SendCalOptions {
    /// Time to wait for a confirming echo after the first send, seconds (non-finite or
    /// negative: the default). Default [`DEFAULT_TIMEOUT_SECS`].
    pub timeout_secs: f64,
}

impl Default for SendCalOptions {
    fn default() -> Self {
        Self {
            timeout_secs: DEFAULT_TIMEOUT_SECS,
        }
    }
}

/// Where a Send Cal is (`window.imulab.status().live.send_cal`:
/// `{"state":"confirmed"}`, `{"state":"not_confirmed","reason":"…"}`, `{"state":"waiting"}`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case", tag = "state", content = "reason")]
pub enum SendCalState {
    /// Sent; waiting for the device's echo.
    Waiting,
    /// The device echoed the packet's values within `MotionCal`'s tolerance.
    Confirmed,
    /// Not confirmed, and why (no echo before the timeout, different values, unplugged, the
    /// source cannot send, no calibration yet).
    NotConfirmed(String),
}

impl SendCalState {
    /// A short label for the status bar.
    pub fn label(&self) -> String {
        match self {
            Self::Waiting => "waiting for the device's echo…".to_owned(),
            Self::Confirmed => "confirmed by the device's echo".to_owned(),
            Self::NotConfirmed(reason) => format!("not confirmed: {reason}"),
        }
    }
}

/// The packet for a magnetometer calibration (µT), zero accelerometer and gyroscope offsets
/// (the GUI then puts its applied biases in with `with_imu_offsets`), each value rounded to
/// the decimals of the sketches' echo (see the module docs). Refused (the one-line reason
/// names the field) when a value is NaN, infinite or beyond `f32`'s range, see
/// [`packet_from_parts`].
///
/// # Errors
/// A value that the packet's `f32` cannot carry.
pub fn packet_for(calibration: &MagCalibration) -> Result<MotionCalPacket, String> {
    packet_from_parts(
        [
            calibration.hard_iron.x,
            calibration.hard_iron.y,
            calibration.hard_iron.z,
        ],
        calibration.field_strength,
        std::array::from_fn(|i| {
            std::array::from_fn(|j| calibration.soft_iron.get((i, j)).copied().unwrap_or(0.0))
        }),
    )
}

/// `packet` with the accelerometer and gyroscope offsets of `imu` (its biases `b_a`, m/s², and
/// `b_g`, rad/s: the packet's model `accel − accel_offset`, `gyro − gyro_offset` has no room for
/// the scales and misalignments), rounded to the 3 decimals the sketches echo them with so that
/// the echo can confirm them; zero offsets without one.
pub fn with_imu_offsets(
    packet: MotionCalPacket,
    imu: Option<&imulab_core::calibration::imu::ImuCorrection>,
) -> MotionCalPacket {
    let Some(imu) = imu else {
        return packet;
    };
    let offsets = |v: &nalgebra::Vector3<f64>| std::array::from_fn(|i| round_to(v[i], 1e3));
    MotionCalPacket {
        accel_offset_m_s2: offsets(&imu.accel_bias_m_per_s2),
        gyro_offset_rad_s: offsets(&imu.gyro_bias_rad_per_s),
        ..packet
    }
}

/// The packet for a hard iron (µT), field strength (µT) and soft-iron matrix (row-major; its
/// upper triangle is sent), rounded as [`packet_for`].
///
/// # Errors
/// A value that is NaN, infinite or beyond `f32`'s range (`|x| > f32::MAX`, which the
/// packet's `f32` would carry as ±inf): `"hard_iron[0] is 1e39, beyond the ±3.4028235e38 of
/// the MotionCal packet's f32: nothing sent"`, naming the field as `imulab calibrate --json`
/// does (`hard_iron[i]`, `field_strength`, `soft_iron[i][j]`, any of the nine). Nothing is
/// sent then: callers build the packet before they write anything.
pub fn packet_from_parts(
    hard_iron_ut: [f64; 3],
    field_strength_ut: f64,
    soft_iron: [[f64; 3]; 3],
) -> Result<MotionCalPacket, String> {
    for (i, v) in hard_iron_ut.iter().enumerate() {
        check_f32_range(&format!("hard_iron[{i}]"), *v)?;
    }
    check_f32_range("field_strength", field_strength_ut)?;
    for (i, row) in soft_iron.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            check_f32_range(&format!("soft_iron[{i}][{j}]"), *v)?;
        }
    }
    let r3 = |v: f64| round_to(v, 1e3);
    let r4 = |v: f64| round_to(v, 1e4);
    // Symmetric by construction: the packet carries the upper triangle only.
    // `i, j < 3` (`from_fn` over 3 × 3 below).
    let s = |i: usize, j: usize| {
        let (a, b) = (i.min(j), i.max(j));
        soft_iron
            .get(a)
            .and_then(|row| row.get(b))
            .map_or(0.0, |v| r4(*v))
    };
    let packet = MotionCalPacket {
        accel_offset_m_s2: [0.0; 3],
        gyro_offset_rad_s: [0.0; 3],
        mag_hard_iron_ut: hard_iron_ut.map(r3),
        field_strength_ut: r3(field_strength_ut),
        soft_iron: std::array::from_fn(|i| std::array::from_fn(|j| s(i, j))),
    };
    // Rounding a value within f32's range stays within it (`as f32` rounds to nearest, so
    // at most to ±f32::MAX); checked anyway, the packet must never carry ±inf.
    if packet
        .cal1_values()
        .iter()
        .chain(&packet.cal2_values())
        .all(|v| v.is_finite())
    {
        Ok(packet)
    } else {
        Err("a value of the calibration became infinite as the packet's f32: nothing sent".into())
    }
}

/// `Ok` when `v` is finite and `|v| ≤ f32::MAX`, else the one-line reason naming `field`.
fn check_f32_range(field: &str, v: f64) -> Result<(), String> {
    let max = f64::from(f32::MAX);
    if v.is_nan() {
        Err(format!(
            "{field} is NaN, which the MotionCal packet cannot carry: nothing sent"
        ))
    } else if v.abs() > max {
        Err(format!(
            "{field} is {v:e}, beyond the ±{:e} of the MotionCal packet's f32 (it would be \
             sent as {}inf): nothing sent",
            f32::MAX,
            if v < 0.0 { "-" } else { "" }
        ))
    } else {
        Ok(())
    }
}

/// `v` rounded to `1/scale` as an `f32` (non-finite values become 0: a packet never carries
/// NaN, and the echo of one could never confirm).
fn round_to(v: f64, scale: f64) -> f32 {
    if v.is_finite() {
        ((v * scale).round() / scale) as f32
    } else {
        0.0
    }
}

/// One Send Cal in progress or finished (see the module docs). Drive it with
/// [`SendCal::step`] after each [`LivePipeline::feed`].
#[derive(Clone, Debug)]
pub struct SendCal {
    packet: MotionCalPacket,
    bytes: [u8; packet::MOTIONCAL_PACKET_LEN],
    options: SendCalOptions,
    started_secs: f64,
    last_send_secs: f64,
    sends: u32,
    /// Console lines up to this number were seen (or predate the latest send).
    seen_line_no: u64,
    /// Echo lines since the latest send.
    echo: CalEcho,
    /// Why the latest complete echo did not confirm, if it did not.
    mismatch: Option<String>,
    state: SendCalState,
    finished_secs: Option<f64>,
}

impl SendCal {
    /// Send `packet` to `source` now (`now_secs`: the caller's clock, seconds) and start
    /// waiting for its echo in `pipeline`'s console.
    pub fn start(
        packet: MotionCalPacket,
        source: &mut dyn LiveSource,
        pipeline: &LivePipeline,
        now_secs: f64,
        options: SendCalOptions,
    ) -> Self {
        let mut this = Self::waiting(packet, options, now_secs);
        if pipeline.format() == Some(imulab_core::formats::FormatKind::XImu3Ascii) {
            this.finish(
                SendCalState::NotConfirmed(XIMU3_NO_PACKET.to_owned()),
                now_secs,
            );
        } else {
            this.send(source, pipeline, now_secs);
        }
        this
    }

    /// A Send Cal that could not start (e.g. no calibration yet), for the status.
    pub fn failed(reason: &str, now_secs: f64) -> Self {
        let mut this = Self::waiting(
            MotionCalPacket::default(),
            SendCalOptions::default(),
            now_secs,
        );
        this.finish(SendCalState::NotConfirmed(reason.to_owned()), now_secs);
        this
    }

    /// Nothing sent yet, waiting from `now_secs`.
    fn waiting(packet: MotionCalPacket, options: SendCalOptions, now_secs: f64) -> Self {
        Self {
            bytes: encode_motioncal_packet(&packet),
            packet,
            options,
            started_secs: now_secs,
            last_send_secs: now_secs,
            sends: 0,
            seen_line_no: 0,
            echo: CalEcho::default(),
            mismatch: None,
            state: SendCalState::Waiting,
            finished_secs: None,
        }
    }

    fn send(&mut self, source: &mut dyn LiveSource, pipeline: &LivePipeline, now_secs: f64) {
        // Lines already in the console predate this send.
        self.seen_line_no = pipeline
            .console()
            .back()
            .map_or(self.seen_line_no, |l| l.line_no.max(self.seen_line_no));
        self.echo = CalEcho::default();
        self.last_send_secs = now_secs;
        match source.write(&self.bytes) {
            Ok(()) => self.sends += 1,
            Err(reason) => self.finish(SendCalState::NotConfirmed(reason), now_secs),
        }
    }

    fn finish(&mut self, state: SendCalState, now_secs: f64) {
        self.state = state;
        self.finished_secs = Some(now_secs);
    }

    fn timeout_secs(&self) -> f64 {
        let t = self.options.timeout_secs;
        if t.is_finite() && t >= 0.0 {
            t
        } else {
            DEFAULT_TIMEOUT_SECS
        }
    }

    /// Look at the console lines that arrived since the last step, resend or decide. Does
    /// nothing once the state is final.
    pub fn step(&mut self, source: &mut dyn LiveSource, pipeline: &LivePipeline, now_secs: f64) {
        if self.state != SendCalState::Waiting {
            return;
        }
        // New console lines, oldest first (the console is ordered by line number).
        let console = pipeline.console();
        let first_new = console.partition_point(|l| l.line_no <= self.seen_line_no);
        for line in console.iter().skip(first_new) {
            self.seen_line_no = line.line_no;
            match parse_echo_line(&line.text) {
                Ok(Some(echo)) => self.echo.update(echo),
                Ok(None) => {}
                Err(e) => self.mismatch = Some(e.to_string()),
            }
            if self.echo.cal1.is_some() && self.echo.cal2.is_some() {
                if packet::confirms(&self.packet, &self.echo) {
                    self.finish(SendCalState::Confirmed, now_secs);
                    return;
                }
                self.mismatch = Some(self.describe_mismatch());
                if self.sends >= MAX_SENDS {
                    let reason = format!(
                        "the device echoed different values ({})",
                        self.mismatch.clone().unwrap_or_default()
                    );
                    self.finish(SendCalState::NotConfirmed(reason), now_secs);
                    return;
                }
            }
        }
        if let SourceState::Disconnected(reason) = source.state() {
            self.finish(
                SendCalState::NotConfirmed(format!("the source closed ({reason})")),
                now_secs,
            );
            return;
        }
        let elapsed = now_secs - self.started_secs;
        if elapsed.is_nan() || elapsed > self.timeout_secs() {
            let reason = match &self.mismatch {
                None if pipeline.format() == Some(imulab_core::formats::FormatKind::XImu3Ascii) => {
                    XIMU3_NO_PACKET.replace("nothing sent", "the packet was ignored")
                }
                Some(m) => format!(
                    "no matching Cal1:/Cal2: echo within {:.1} s ({m})",
                    self.timeout_secs()
                ),
                None => format!(
                    "no Cal1:/Cal2: echo from the device within {:.1} s after {} send{} (is \
                     the calibration sketch running?)",
                    self.timeout_secs(),
                    self.sends,
                    if self.sends == 1 { "" } else { "s" }
                ),
            };
            self.finish(SendCalState::NotConfirmed(reason), now_secs);
            return;
        }
        if (self.mismatch.is_none() || self.sends < MAX_SENDS)
            && now_secs - self.last_send_secs >= RESEND_AFTER_SECS
            && elapsed + RESEND_AFTER_SECS * 0.25 < self.timeout_secs()
        {
            self.send(source, pipeline, now_secs);
        }
    }

    /// The first value of the echo that differs from the packet, in words.
    fn describe_mismatch(&self) -> String {
        const CAL1_NAMES: [&str; 10] = [
            "accel offset x",
            "accel offset y",
            "accel offset z",
            "gyro offset x",
            "gyro offset y",
            "gyro offset z",
            "hard iron x",
            "hard iron y",
            "hard iron z",
            "field strength",
        ];
        const CAL2_NAMES: [&str; 9] = [
            "soft iron xx",
            "soft iron xy",
            "soft iron xz",
            "soft iron yx",
            "soft iron yy",
            "soft iron yz",
            "soft iron zx",
            "soft iron zy",
            "soft iron zz",
        ];
        let cal1 = self.echo.cal1.unwrap_or_default();
        let cal2 = self.echo.cal2.unwrap_or_default();
        let pairs = cal1
            .iter()
            .zip(self.packet.cal1_values())
            .zip(CAL1_NAMES)
            .chain(cal2.iter().zip(self.packet.cal2_values()).zip(CAL2_NAMES));
        for ((echoed, sent), name) in pairs {
            if !packet::echo_value_matches(*echoed, sent) {
                return format!("{name}: sent {sent}, echoed {echoed}");
            }
        }
        "values differ".to_owned()
    }

    /// Where it is.
    pub fn state(&self) -> &SendCalState {
        &self.state
    }

    /// The packet's contents.
    pub fn packet(&self) -> &MotionCalPacket {
        &self.packet
    }

    /// The 68 bytes sent.
    pub fn bytes(&self) -> &[u8; packet::MOTIONCAL_PACKET_LEN] {
        &self.bytes
    }

    /// Times the packet was written.
    pub fn sends(&self) -> u32 {
        self.sends
    }

    /// Seconds from the first send to the decision (`None` while waiting).
    pub fn elapsed_secs(&self) -> Option<f64> {
        self.finished_secs.map(|t| t - self.started_secs)
    }

    /// The status for the bridge.
    pub fn status(&self) -> SendCalStatus {
        SendCalStatus {
            state: self.state.clone(),
            sends: self.sends,
            hard_iron_ut: self.packet.mag_hard_iron_ut,
        }
    }
}

/// Send Cal in the bridge status (`window.imulab.status().live.send_cal`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SendCalStatus {
    /// Where it is: `{"state":"waiting"|"confirmed"|"not_confirmed","reason":…}`.
    #[serde(flatten)]
    pub state: SendCalState,
    /// Times the packet was written.
    pub sends: u32,
    /// The hard iron sent, µT.
    pub hard_iron_ut: [f32; 3],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::{PipelineOptions, SimDevice};
    use nalgebra::{Matrix3, Vector3};

    /// A source that records writes and hands back what the test queues.
    struct Loopback {
        written: Vec<Vec<u8>>,
        queued: Vec<u8>,
        state: SourceState,
    }

    impl LiveSource for Loopback {
        fn name(&self) -> String {
            "loopback".into()
        }
        fn poll(&mut self, _now_secs: f64) -> Vec<u8> {
            std::mem::take(&mut self.queued)
        }
        fn state(&self) -> SourceState {
            self.state.clone()
        }
        fn disconnect(&mut self, reason: &str) {
            self.state = SourceState::Disconnected(reason.into());
        }
        fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
            self.written.push(bytes.to_vec());
            Ok(())
        }
    }

    fn calibration() -> MagCalibration {
        MagCalibration {
            hard_iron: Vector3::new(1.234_56, -12.0, 35.5),
            soft_iron: Matrix3::new(1.08, 0.01, 0.0, 0.01, 0.94, -0.02, 0.0, -0.02, 1.0),
            field_strength: 48.9,
            ..MagCalibration::identity(48.9)
        }
    }

    fn echo_text(p: &MotionCalPacket, bump: f32) -> String {
        let c1: Vec<String> = p
            .cal1_values()
            .iter()
            .enumerate()
            .map(|(i, v)| format!("{:.3}", if i == 6 { v + bump } else { *v }))
            .collect();
        let c2: Vec<String> = p.cal2_values().iter().map(|v| format!("{v:.4}")).collect();
        format!("Cal1:{}\r\nCal2:{}\r\n", c1.join(","), c2.join(","))
    }

    fn run(bump: Option<f32>) -> (SendCal, Loopback) {
        let mut src = Loopback {
            written: Vec::new(),
            queued: Vec::new(),
            state: SourceState::Streaming,
        };
        let mut pipeline = LivePipeline::new(PipelineOptions::default());
        // An old calibration echoed before the send does not count.
        let old = packet_from_parts(
            [0.0; 3],
            50.0,
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        )
        .expect("in range");
        pipeline.feed(echo_text(&old, 0.0).as_bytes(), 0.0);
        let mut sc = SendCal::start(
            packet_for(&calibration()).expect("in range"),
            &mut src,
            &pipeline,
            0.0,
            SendCalOptions::default(),
        );
        let mut now = 0.0;
        let mut echoed = 0;
        while *sc.state() == SendCalState::Waiting && now < 10.0 {
            now += 0.05;
            // The device echoes each packet it receives, on the next poll.
            if let Some(bump) = bump
                && echoed < src.written.len()
            {
                src.queued = echo_text(sc.packet(), bump).into_bytes();
                echoed = src.written.len();
            }
            let bytes = src.poll(now);
            pipeline.feed(&bytes, now);
            sc.step(&mut src, &pipeline, now);
        }
        (sc, src)
    }

    #[test]
    fn values_beyond_f32_are_refused_naming_the_field() {
        let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let err = packet_from_parts([1e39, 0.0, 0.0], 50.0, identity).expect_err("1e39");
        assert!(err.starts_with("hard_iron[0] is 1e39, beyond"), "{err}");
        assert!(
            err.contains("inf") && err.ends_with("nothing sent"),
            "{err}"
        );
        let err = packet_from_parts([0.0, -1e39, 0.0], 50.0, identity).expect_err("-1e39");
        assert!(
            err.starts_with("hard_iron[1] is -1e39") && err.contains("-inf"),
            "{err}"
        );
        let err = packet_from_parts([0.0; 3], f64::INFINITY, identity).expect_err("inf");
        assert!(err.starts_with("field_strength is inf"), "{err}");
        let mut soft = identity;
        soft[2][1] = f64::NAN;
        let err = packet_from_parts([0.0; 3], 50.0, soft).expect_err("NaN");
        assert_eq!(
            err,
            "soft_iron[2][1] is NaN, which the MotionCal packet cannot carry: nothing sent"
        );
        // The edge: f32::MAX itself fits (and is sent as f32::MAX); the next f64 up beyond
        // the half-ulp that `as f32` would round down is refused all the same.
        let max = f64::from(f32::MAX);
        let p = packet_from_parts([max, -max, 0.0], 50.0, identity).expect("fits");
        assert_eq!(p.mag_hard_iron_ut[0].to_bits(), f32::MAX.to_bits());
        assert_eq!(p.mag_hard_iron_ut[1].to_bits(), (-f32::MAX).to_bits());
        assert!(packet_from_parts([max * (1.0 + 1e-15), 0.0, 0.0], 50.0, identity).is_err());
        // The GUI's path, the calibration in force.
        let mut cal = calibration();
        cal.soft_iron[(0, 1)] = 4e38;
        let err = packet_for(&cal).expect_err("4e38");
        assert!(err.starts_with("soft_iron[0][1] is 4e38"), "{err}");
    }

    #[test]
    fn the_send_cal_button_refuses_it_and_the_device_gets_nothing() {
        let mut session =
            crate::live::LiveSession::connect_sim(&crate::live::SimDeviceConfig::default());
        let mut cal = calibration();
        cal.hard_iron.z = -1e39;
        session.set_fixed_calibration(Some(cal));
        let mut now = 0.0;
        for _ in 0..30 {
            now += 0.05;
            session.step(now);
        }
        session.send_cal();
        for _ in 0..60 {
            now += 0.05;
            session.step(now);
        }
        let state = session.send_cal_result().map(SendCal::state);
        let Some(SendCalState::NotConfirmed(reason)) = state else {
            panic!("{state:?}");
        };
        assert!(reason.starts_with("hard_iron[2] is -1e39"), "{reason}");
        let sim = session.source().as_sim().expect("the simulated device");
        assert_eq!(sim.packets_received(), 0);
        assert!(sim.stored_calibration().is_none());
        // In range, the same button sends it and the device stores it.
        session.set_fixed_calibration(Some(calibration()));
        session.send_cal();
        for _ in 0..60 {
            now += 0.05;
            session.step(now);
        }
        assert_eq!(
            session.source().as_sim().map(SimDevice::packets_received),
            Some(1)
        );
    }

    #[test]
    fn rounded_packet_is_confirmed_by_a_three_decimal_echo() {
        let p = packet_for(&calibration()).expect("in range");
        // 1.23456 → 1.235: what a 3-decimal echo prints, so MotionCal's tolerance holds.
        assert!((p.mag_hard_iron_ut[0] - 1.235).abs() < 1e-6);
        assert!((p.soft_iron[1][2] + 0.02).abs() < 1e-6);
        assert_eq!(p.soft_iron[2][1].to_bits(), p.soft_iron[1][2].to_bits());
        let (sc, src) = run(Some(0.0));
        assert_eq!(*sc.state(), SendCalState::Confirmed);
        assert_eq!(src.written[0].len(), 68);
        assert_eq!(src.written[0], sc.bytes().to_vec());
    }

    #[test]
    fn wrong_echo_and_silence_are_not_confirmed() {
        let (sc, src) = run(Some(1.0));
        let SendCalState::NotConfirmed(reason) = sc.state() else {
            panic!("{:?}", sc.state());
        };
        assert!(reason.contains("hard iron x"), "{reason}");
        assert_eq!(src.written.len(), MAX_SENDS as usize);
        let (sc, src) = run(None);
        let SendCalState::NotConfirmed(reason) = sc.state() else {
            panic!("{:?}", sc.state());
        };
        assert!(reason.contains("no Cal1:/Cal2: echo"), "{reason}");
        // Silence: resent every second through the 5 s timeout (at 0, 1, 2, 3 and 4 s).
        assert_eq!(src.written.len(), 5);
        let t = sc.elapsed_secs().expect("finished");
        assert!(
            (DEFAULT_TIMEOUT_SECS..DEFAULT_TIMEOUT_SECS + 0.1).contains(&t),
            "{t}"
        );
    }

    #[test]
    fn the_imu_biases_go_in_the_packets_offsets_rounded_as_echoed() {
        use imulab_core::calibration::imu::ImuCorrection;
        use nalgebra::{Matrix3, Vector3};
        let packet = packet_from_parts(
            [1.0, 2.0, 3.0],
            50.0,
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        )
        .expect("packet");
        assert_eq!(with_imu_offsets(packet, None), packet);
        let imu = ImuCorrection {
            gyro_bias_rad_per_s: Vector3::new(0.013_96, -0.0004, 0.002_26),
            gyro_matrix: Matrix3::identity() * 1.01,
            accel_bias_m_per_s2: Vector3::new(0.027_4, -0.1, 0.0),
            accel_matrix: Matrix3::identity(),
        };
        let p = with_imu_offsets(packet, Some(&imu));
        let near = |a: [f32; 3], b: [f32; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-7);
        assert!(near(p.gyro_offset_rad_s, [0.014, 0.0, 0.002]), "{p:?}");
        assert!(near(p.accel_offset_m_s2, [0.027, -0.1, 0.0]), "{p:?}");
        // The magnetometer's part as it was.
        assert_eq!(
            MotionCalPacket {
                accel_offset_m_s2: packet.accel_offset_m_s2,
                gyro_offset_rad_s: packet.gyro_offset_rad_s,
                ..p
            },
            packet
        );
    }
}
