//! The simulated device: core's simulator streamed in real time as serial text, so the same
//! parsing path is exercised as with a real board.
//!
//! The motion is simulated in blocks of [`BLOCK_SECS`]: each block starts from the previous
//! block's last true orientation (with its own seed, so the motion does not repeat), which
//! keeps the orientation continuous and the gyro consistent with the truth. Samples are
//! generated on demand from the elapsed time the app passes in, at most
//! [`MAX_SAMPLES_PER_POLL`] per poll; after a stall of more than [`MAX_BACKLOG_SECS`] (a
//! background tab) the device skips ahead in wall time rather than catching up in a burst.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::collections::VecDeque;
use std::fmt::Write as _;

use imulab_core::STANDARD_GRAVITY_M_PER_S2;
use imulab_core::formats::ImuSample;
use imulab_core::formats::write::{CsvWriteOptions, xio_csv_string};
use imulab_core::sim::{
    GuidedSession, MotionConfig, SimConfig, SimError, SimOutput, grades, simulate,
};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use imulab_core::calibration::packet::{
    MOTIONCAL_HEADER, MOTIONCAL_PACKET_LEN, MotionCalPacket, crc16_modbus, decode_motioncal_packet,
};

use super::{LiveSource, MAX_BYTES_PER_POLL, SourceState};

/// Length of one simulated block, seconds.
pub const BLOCK_SECS: f64 = 2.0;

/// Most samples generated per poll (a second at 1 kHz).
pub const MAX_SAMPLES_PER_POLL: usize = 1000;

/// Backlog beyond which the device skips ahead instead of catching up, seconds.
pub const MAX_BACKLOG_SECS: f64 = 1.0;

/// Truth entries kept for [`SimDevice::truth_at`] (the last ~4 s at 1 kHz).
const TRUTH_KEPT: usize = 4096;

/// Largest gyro bias per axis the simulated device accepts, °/s (a consumer-grade gyro's
/// turn-on bias is a few °/s at most).
pub const MAX_GYRO_BIAS_DEG_PER_S: f64 = 5.0;

/// The serial protocol the simulated device speaks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SimProtocol {
    /// `MotionCal` / `Adafruit_Sensor_Calibration` `Raw:` lines (integer counts, no
    /// timestamps; 1/8192 g, 1/16 °/s, 0.1 µT).
    #[default]
    MotionCalRaw,
    /// x-io CSV: a header line, then `Time (s),gyro °/s,accel g,mag µT` rows.
    XioCsv,
}

impl SimProtocol {
    /// Both protocols, for the UI.
    pub const ALL: [Self; 2] = [Self::MotionCalRaw, Self::XioCsv];

    /// The name shown in the UI.
    pub fn label(self) -> &'static str {
        match self {
            Self::MotionCalRaw => "MotionCal Raw:",
            Self::XioCsv => "x-io CSV",
        }
    }
}

/// What the simulated device answers to a calibration packet (Send Cal).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SimEcho {
    /// Accept a valid packet and echo it in `Cal1:` / `Cal2:` lines, as the Adafruit and PJRC
    /// calibration sketches do.
    #[default]
    Correct,
    /// Accept it but echo a hard iron x 1 µT off (a firmware that stores something else):
    /// Send Cal must say "not confirmed".
    Corrupt,
    /// Accept it and print nothing (an old sketch): Send Cal times out.
    Silent,
}

/// The simulated device's settings, each with its unit and default.
#[derive(Clone, Debug, PartialEq)]
pub struct SimDeviceConfig {
    /// Output rate, Hz, clamped to 10–1000. Default 100.
    pub rate_hz: f64,
    /// Protocol. Default `MotionCal` `Raw:`.
    pub protocol: SimProtocol,
    /// Noise scale (≥ 0): 1 is the simulator's default sensor noise (gyro 2e-4 rad/s/√Hz,
    /// accel 2e-3 m/s²/√Hz, mag 0.2 µT), 0 none. Default 1.
    pub noise_scale: f64,
    /// Hard-iron offset, µT. Default (20, −12, 35).
    pub hard_iron_ut: Vector3<f64>,
    /// Soft-iron scale per axis of the calibration model (`soft_iron = diag(scale)`), each
    /// clamped to 0.5–2. Default (1.08, 0.94, 1.0).
    pub soft_iron_scale: Vector3<f64>,
    /// Constant gyro bias added to every gyro reading, body frame, rad/s, each axis clamped to
    /// ±[`MAX_GYRO_BIAS_DEG_PER_S`] °/s. Default (0.6, −0.9, 0.4) °/s: the residual bias of a
    /// consumer-grade MEMS gyro after its factory trim, which the filters have to learn.
    pub gyro_bias_rad_per_s: Vector3<f64>,
    /// Peak angular rate per axis of the tumbling motion, rad/s, clamped to 0–10. Default 1.
    pub motion_amplitude_rad_per_s: f64,
    /// Seed of the motion and noise. Default 1.
    pub seed: u64,
    /// Answer to a calibration packet. Default [`SimEcho::Correct`].
    pub echo: SimEcho,
    /// Play a guided IMU calibration session (core's [`GuidedSession::planned`]: a rest, then
    /// the guided page's planned attitudes, each held as long as the page asks, with hand turns
    /// between them, about 2 minutes) on a consumer IMU's gyro and
    /// accelerometer errors (an MPU-6050's, drawn from `seed`), then tumble on with the
    /// same sensor. Default `false`.
    pub guided_imu: bool,
}

/// The sensor grade a guided session is played on (core's `sim::grades`).
pub const GUIDED_GRADE: &str = "mpu6050";

impl Default for SimDeviceConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            protocol: SimProtocol::MotionCalRaw,
            noise_scale: 1.0,
            hard_iron_ut: Vector3::new(20.0, -12.0, 35.0),
            soft_iron_scale: Vector3::new(1.08, 0.94, 1.0),
            gyro_bias_rad_per_s: Vector3::new(0.6, -0.9, 0.4).map(f64::to_radians),
            motion_amplitude_rad_per_s: 1.0,
            seed: 1,
            echo: SimEcho::Correct,
            guided_imu: false,
        }
    }
}

impl SimDeviceConfig {
    /// The configuration with every value in its range (non-finite values get the default).
    #[must_use]
    pub fn clamped(&self) -> Self {
        let d = Self::default();
        let fin = |v: f64, default: f64| if v.is_finite() { v } else { default };
        Self {
            rate_hz: fin(self.rate_hz, d.rate_hz).clamp(10.0, 1000.0),
            protocol: self.protocol,
            noise_scale: fin(self.noise_scale, 1.0).clamp(0.0, 100.0),
            hard_iron_ut: self
                .hard_iron_ut
                .map(|v| fin(v, 0.0).clamp(-2000.0, 2000.0)),
            soft_iron_scale: self.soft_iron_scale.map(|v| fin(v, 1.0).clamp(0.5, 2.0)),
            gyro_bias_rad_per_s: {
                let max = MAX_GYRO_BIAS_DEG_PER_S.to_radians();
                self.gyro_bias_rad_per_s
                    .map(|v| fin(v, 0.0).clamp(-max, max))
            },
            motion_amplitude_rad_per_s: fin(self.motion_amplitude_rad_per_s, 1.0).clamp(0.0, 10.0),
            seed: self.seed,
            echo: self.echo,
            guided_imu: self.guided_imu,
        }
    }

    /// The soft-iron matrix of the calibration model.
    pub fn soft_iron(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.clamped().soft_iron_scale)
    }
}

/// The simulated device (see the module docs).
pub struct SimDevice {
    config: SimDeviceConfig,
    state: SourceState,
    /// App time of the first poll (sample 0), seconds.
    start_secs: Option<f64>,
    /// Samples emitted so far.
    emitted: u64,
    /// Samples of the current block not yet emitted, with their truth.
    pending: VecDeque<(ImuSample, UnitQuaternion<f64>)>,
    blocks: u64,
    last_truth: UnitQuaternion<f64>,
    /// `(time_secs, earth_from_body)` of the latest emitted samples.
    truth: VecDeque<(f64, UnitQuaternion<f64>)>,
    header_sent: bool,
    skipped_secs: f64,
    error: Option<String>,
    /// The calibration receiver (Adafruit's `receiveCalibration`): bytes of a packet so far.
    cal_rx: Vec<u8>,
    /// The calibration the device stored, from the latest valid packet.
    stored: Option<MotionCalPacket>,
    /// Valid packets received.
    packets_received: u32,
    /// Text the device prints before its next samples (the echo).
    out_text: Vec<u8>,
    /// The guided session's configuration (its sensor errors are the device's from then on).
    guided: Option<SimConfig>,
}

impl SimDevice {
    /// A device that starts streaming at its first poll.
    pub fn new(config: &SimDeviceConfig) -> Self {
        Self {
            config: config.clamped(),
            state: SourceState::Connecting,
            start_secs: None,
            emitted: 0,
            pending: VecDeque::new(),
            blocks: 0,
            // Lying flat, z up, x north (roll 180° in NED), as the demo starts.
            last_truth: UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            truth: VecDeque::new(),
            header_sent: false,
            skipped_secs: 0.0,
            error: None,
            cal_rx: Vec::with_capacity(MOTIONCAL_PACKET_LEN),
            stored: None,
            packets_received: 0,
            out_text: Vec::new(),
            guided: None,
        }
    }

    /// The configuration of the guided session the device plays (see
    /// [`SimDeviceConfig::guided_imu`]): its sensor errors are the truth a calibration is
    /// compared with.
    pub fn guided_session(&self) -> Option<&SimConfig> {
        self.guided.as_ref()
    }

    /// The whole guided session into `pending`, once.
    fn play_guided(&mut self) {
        let c = &self.config;
        let session = GuidedSession::planned();
        let base = session.config(SimConfig {
            rate_hz: c.rate_hz,
            seed: c.seed,
            initial_earth_from_body: self.last_truth,
            hard_iron_ut: c.hard_iron_ut,
            soft_iron: c.soft_iron(),
            ..SimConfig::default()
        });
        let config = grades::grade(GUIDED_GRADE).map_or(base.clone(), |g| g.apply(base));
        self.push_output(session.simulate(&config));
        self.guided = Some(config);
    }

    /// The calibration the device stored from the latest valid packet (Send Cal), if any. The
    /// device keeps streaming raw readings, as the calibration sketches do.
    pub fn stored_calibration(&self) -> Option<&MotionCalPacket> {
        self.stored.as_ref()
    }

    /// Valid calibration packets received.
    pub fn packets_received(&self) -> u32 {
        self.packets_received
    }

    /// One byte into the calibration receiver, as `Adafruit_Sensor_Calibration`'s example
    /// sketches (`receiveCalibration`) do it: wait for the header `117, 84`, collect 68 bytes,
    /// accept when the CRC-16/MODBUS over all 68 is 0, else resynchronise on a later header.
    fn receive_byte(&mut self, b: u8) {
        let n = self.cal_rx.len();
        if (n == 0 && b != MOTIONCAL_HEADER[0]) || (n == 1 && b != MOTIONCAL_HEADER[1]) {
            self.cal_rx.clear();
            return;
        }
        self.cal_rx.push(b);
        if self.cal_rx.len() < MOTIONCAL_PACKET_LEN {
            return;
        }
        if crc16_modbus(&self.cal_rx) == 0
            && let Ok(p) = decode_motioncal_packet(&self.cal_rx)
        {
            self.cal_rx.clear();
            self.accept(p);
            return;
        }
        // A header later in the data may start the real packet.
        let restart = (2..MOTIONCAL_PACKET_LEN - 1)
            .find(|&i| self.cal_rx.get(i..i + 2) == Some(&MOTIONCAL_HEADER[..]));
        if let Some(i) = restart {
            self.cal_rx.drain(..i);
        } else {
            let last_is_start = self.cal_rx.last() == Some(&MOTIONCAL_HEADER[0]);
            self.cal_rx.clear();
            if last_is_start {
                self.cal_rx.push(MOTIONCAL_HEADER[0]);
            }
        }
    }

    /// Store a valid packet and queue the echo the configuration asks for.
    fn accept(&mut self, p: MotionCalPacket) {
        self.stored = Some(p);
        self.packets_received += 1;
        let mut cal1 = p.cal1_values();
        match self.config.echo {
            SimEcho::Silent => return,
            SimEcho::Corrupt => cal1[6] += 1.0,
            SimEcho::Correct => {}
        }
        // The sketches print Cal1: with 3 decimals and the soft iron with 4.
        let cal1: Vec<String> = cal1.iter().map(|v| format!("{v:.3}")).collect();
        let cal2: Vec<String> = p.cal2_values().iter().map(|v| format!("{v:.4}")).collect();
        let text = format!("Cal1:{}\r\nCal2:{}\r\n", cal1.join(","), cal2.join(","));
        // Bounded: a flood of packets keeps only the latest few echoes.
        if self.out_text.len() > 4096 {
            self.out_text.clear();
        }
        self.out_text.extend_from_slice(text.as_bytes());
    }

    /// The (clamped) configuration.
    pub fn config(&self) -> &SimDeviceConfig {
        &self.config
    }

    /// Samples emitted so far.
    pub fn emitted(&self) -> u64 {
        self.emitted
    }

    /// The true gyro bias, body frame, rad/s.
    pub fn gyro_bias_rad_per_s(&self) -> Vector3<f64> {
        self.config.gyro_bias_rad_per_s
    }

    /// The true hard iron, µT.
    pub fn hard_iron_ut(&self) -> Vector3<f64> {
        self.config.hard_iron_ut
    }

    /// The true orientation `earth_from_body` (NED) of the emitted sample at `time_secs` (the
    /// sample's own time, as the parser reports it), if it is among the last few thousand.
    pub fn truth_at(&self, time_secs: f64) -> Option<UnitQuaternion<f64>> {
        let period = 1.0 / self.config.rate_hz;
        let i = self
            .truth
            .partition_point(|(t, _)| *t < time_secs - 0.25 * period);
        self.truth
            .get(i)
            .filter(|(t, _)| (t - time_secs).abs() < 0.5 * period)
            .map(|(_, q)| *q)
    }

    /// The latest emitted sample's time and true orientation.
    pub fn latest_truth(&self) -> Option<(f64, UnitQuaternion<f64>)> {
        self.truth.back().copied()
    }

    /// Wall time skipped after stalls, seconds.
    pub fn skipped_secs(&self) -> f64 {
        self.skipped_secs
    }

    /// Simulate the next block into `pending`.
    fn next_block(&mut self) {
        let c = &self.config;
        let noise = c.noise_scale;
        let defaults = SimConfig::default();
        let block = SimConfig {
            // One extra sample: sample 0 repeats the previous block's last orientation.
            duration_secs: BLOCK_SECS + 0.5 / c.rate_hz,
            rate_hz: c.rate_hz,
            seed: c.seed.wrapping_mul(1_000_003).wrapping_add(self.blocks),
            motion: MotionConfig {
                amplitude_rad_per_s: c.motion_amplitude_rad_per_s,
                rest_periods: Vec::new(),
                ..MotionConfig::default()
            },
            initial_earth_from_body: self.last_truth,
            gyro_noise_density_rad_per_s_sqrt_hz: defaults.gyro_noise_density_rad_per_s_sqrt_hz
                * noise,
            accel_noise_density_m_per_s2_sqrt_hz: defaults.accel_noise_density_m_per_s2_sqrt_hz
                * noise,
            mag_noise_ut: defaults.mag_noise_ut * noise,
            hard_iron_ut: c.hard_iron_ut,
            soft_iron: c.soft_iron(),
            gyro_bias_rad_per_s: c.gyro_bias_rad_per_s,
            ..defaults
        };
        let block = match &self.guided {
            // The same sensor after its guided session.
            Some(g) => SimConfig {
                gyro_bias_walk_rad_per_s_sqrt_s: g.gyro_bias_walk_rad_per_s_sqrt_s,
                gyro_noise_density_rad_per_s_sqrt_hz: g.gyro_noise_density_rad_per_s_sqrt_hz,
                gyro_scale_error: g.gyro_scale_error,
                gyro_cross_axis: g.gyro_cross_axis,
                gyro_bias_rad_per_s: g.gyro_bias_rad_per_s,
                accel_noise_density_m_per_s2_sqrt_hz: g.accel_noise_density_m_per_s2_sqrt_hz,
                accel_bias_m_per_s2: g.accel_bias_m_per_s2,
                accel_scale_error: g.accel_scale_error,
                accel_cross_axis: g.accel_cross_axis,
                ..block
            },
            None => block,
        };
        self.push_simulated(&block);
    }

    /// Simulate `config` into `pending`, from the previous block's last orientation.
    fn push_simulated(&mut self, config: &SimConfig) {
        self.push_output(simulate(config));
    }

    /// A simulated block into `pending`, or the simulator's refusal as the device's error.
    fn push_output(&mut self, output: Result<SimOutput, SimError>) {
        let c = &self.config;
        match output {
            Ok(out) => {
                let skip = usize::from(self.blocks > 0);
                let base = self.emitted + self.pending.len() as u64;
                for (k, (s, q)) in out
                    .samples
                    .iter()
                    .zip(&out.truth.earth_from_body)
                    .skip(skip)
                    .enumerate()
                {
                    let index = base + k as u64;
                    let sample = ImuSample {
                        time_secs: index as f64 / c.rate_hz,
                        ..*s
                    };
                    self.pending.push_back((sample, *q));
                }
                if let Some(q) = out.truth.earth_from_body.last() {
                    self.last_truth = *q;
                }
                self.blocks += 1;
            }
            Err(e) => {
                let message = format!("simulator: {e}");
                self.state = SourceState::Disconnected(message.clone());
                self.error = Some(message);
            }
        }
    }

    /// Text for `samples` in the device's protocol.
    fn encode(&mut self, samples: &[ImuSample]) -> Vec<u8> {
        match self.config.protocol {
            SimProtocol::MotionCalRaw => {
                let mut s = String::with_capacity(samples.len() * 48);
                for x in samples {
                    let a = x.accel_m_per_s2.unwrap_or_else(Vector3::zeros)
                        * (8192.0 / STANDARD_GRAVITY_M_PER_S2);
                    let g = x.gyro_rad_per_s.unwrap_or_else(Vector3::zeros)
                        * (16.0 * 180.0 / std::f64::consts::PI);
                    let m = x.mag_ut.unwrap_or_else(Vector3::zeros) * 10.0;
                    let r = |v: f64| v.round().clamp(-32768.0, 32767.0);
                    // Writing into a String cannot fail.
                    let _ = writeln!(
                        s,
                        "Raw:{},{},{},{},{},{},{},{},{}",
                        r(a.x),
                        r(a.y),
                        r(a.z),
                        r(g.x),
                        r(g.y),
                        r(g.z),
                        r(m.x),
                        r(m.y),
                        r(m.z)
                    );
                }
                s.into_bytes()
            }
            SimProtocol::XioCsv => {
                let text = xio_csv_string(
                    samples,
                    &CsvWriteOptions {
                        significant_digits: Some(7),
                    },
                );
                if self.header_sent {
                    text.split_once('\n')
                        .map(|(_, rows)| rows.as_bytes().to_vec())
                        .unwrap_or_default()
                } else {
                    self.header_sent = true;
                    text.into_bytes()
                }
            }
        }
    }
}

impl LiveSource for SimDevice {
    fn name(&self) -> String {
        format!(
            "Simulated device ({:.0} Hz, {})",
            self.config.rate_hz,
            self.config.protocol.label()
        )
    }

    fn poll(&mut self, now_secs: f64) -> Vec<u8> {
        if !matches!(self.state, SourceState::Connecting | SourceState::Streaming)
            || !now_secs.is_finite()
        {
            return Vec::new();
        }
        let start = *self.start_secs.get_or_insert(now_secs);
        self.state = SourceState::Streaming;
        let rate = self.config.rate_hz;
        let elapsed = (now_secs - start).max(0.0);
        // Samples due: sample k is sent once its time k/rate has come.
        let due = (elapsed * rate).floor() as u64 + 1;
        let mut backlog = due.saturating_sub(self.emitted);
        let max_backlog = (MAX_BACKLOG_SECS * rate) as u64;
        if backlog > max_backlog {
            // A stall: skip the wall time, not the samples (the stream just pauses).
            let skip = (backlog - max_backlog) as f64 / rate;
            self.start_secs = Some(start + skip);
            self.skipped_secs += skip;
            backlog = max_backlog;
        }
        let n = (backlog as usize).min(MAX_SAMPLES_PER_POLL);
        let mut samples = Vec::with_capacity(n);
        while samples.len() < n {
            if self.pending.is_empty() {
                if self.config.guided_imu && self.guided.is_none() {
                    self.play_guided();
                } else {
                    self.next_block();
                }
                if self.pending.is_empty() {
                    break;
                }
            }
            if let Some((s, q)) = self.pending.pop_front() {
                self.truth.push_back((s.time_secs, q));
                if self.truth.len() > TRUTH_KEPT {
                    self.truth.pop_front();
                }
                samples.push(s);
            }
        }
        self.emitted += samples.len() as u64;
        // The echo of a calibration packet comes before the next samples, at a line start.
        let mut bytes = std::mem::take(&mut self.out_text);
        bytes.extend_from_slice(&self.encode(&samples));
        bytes.truncate(MAX_BYTES_PER_POLL);
        bytes
    }

    fn state(&self) -> SourceState {
        self.state.clone()
    }

    fn disconnect(&mut self, reason: &str) {
        if !matches!(self.state, SourceState::Disconnected(_)) {
            self.state = SourceState::Disconnected(reason.to_owned());
        }
    }

    fn nominal_rate_hz(&self) -> Option<f64> {
        Some(self.config.rate_hz)
    }

    fn as_sim(&self) -> Option<&SimDevice> {
        Some(self)
    }

    /// The device's serial input: calibration packets (Send Cal) are accepted as the Adafruit
    /// library's example sketches do and echoed at the next poll (see [`SimEcho`]); other
    /// bytes are ignored, as there.
    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        if let SourceState::Disconnected(reason) = &self.state {
            return Err(format!("the simulated device is disconnected ({reason})"));
        }
        for &b in bytes {
            self.receive_byte(b);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_in_real_time_and_bounded_per_poll() {
        let mut sim = SimDevice::new(&SimDeviceConfig {
            rate_hz: 1000.0,
            ..SimDeviceConfig::default()
        });
        assert_eq!(sim.state(), SourceState::Connecting);
        let mut lines = 0;
        for frame in 0..=600 {
            let bytes = sim.poll(100.0 + f64::from(frame) / 60.0);
            assert!(bytes.len() <= MAX_BYTES_PER_POLL);
            lines += super::super::pipeline::count_byte(&bytes, b'\n');
        }
        assert_eq!(sim.state(), SourceState::Streaming);
        // 10 s at 1 kHz, plus sample 0.
        assert_eq!(lines, 10_001);
        // A stall of a minute does not make a burst.
        let bytes = sim.poll(170.0);
        let n = super::super::pipeline::count_byte(&bytes, b'\n');
        assert!(n <= MAX_SAMPLES_PER_POLL, "{n}");
        assert!(sim.skipped_secs() > 58.0);
        sim.disconnect("test");
        assert!(sim.poll(171.0).is_empty());
        assert_eq!(sim.state(), SourceState::Disconnected("test".into()));
    }

    #[test]
    fn blocks_join_continuously() {
        let mut sim = SimDevice::new(&SimDeviceConfig::default());
        let mut prev: Option<(f64, UnitQuaternion<f64>)> = None;
        for frame in 0..600 {
            sim.poll(f64::from(frame) / 60.0);
            let (t, q) = sim.latest_truth().expect("truth");
            if let Some((t0, q0)) = prev {
                // |ω| ≤ √3 rad/s: the orientation moves little between frames.
                let dt = t - t0;
                assert!(q.angle_to(&q0) <= 1.8 * dt + 1e-9, "frame {frame}");
            }
            prev = Some((t, q));
        }
    }

    #[test]
    fn a_guided_session_plays_first_then_the_same_sensor_tumbles_on() {
        let mut sim = SimDevice::new(&SimDeviceConfig {
            guided_imu: true,
            protocol: SimProtocol::XioCsv,
            ..SimDeviceConfig::default()
        });
        assert!(sim.guided_session().is_none());
        sim.poll(0.0);
        let session = sim.guided_session().expect("the session").clone();
        // It starts with the rest "still" is learnt from.
        let rest = &session.motion.rest_periods[0];
        assert!(rest.start_secs.abs() < 1e-12 && rest.duration_secs >= 2.0);
        for frame in 1..=1300 {
            sim.poll(f64::from(frame) * 0.1);
        }
        // Past the session's 118.5 s: blocks again, with the session's sensor errors.
        assert!(sim.emitted() > 12_000, "{}", sim.emitted());
        assert!(sim.blocks > 1);
        assert_eq!(sim.guided_session(), Some(&session));
        assert!(session.gyro_scale_error.norm() > 0.0);
    }
}
