//! The app's live session: one source, its pipeline, an optional recording, and what the
//! Orientation mode shows while live.

use imulab_core::formats::FormatKind;
use nalgebra::{UnitQuaternion, Vector3};

use super::{
    LiveAction, LivePipeline, LiveSource, LiveStatus, PipelineOptions, Recorder, SendCal,
    SendCalOptions, SimDevice, SimDeviceConfig, SourceRequest, SourceState,
};
use crate::convert;
use crate::panels::readouts::ReadoutInput;
use crate::render::PointCloud;

/// A live session (see the module docs of [`super`]).
pub struct LiveSession {
    source: Box<dyn LiveSource>,
    /// What was opened, for [`LiveAction::Reconnect`] (`None`: a source handed in directly).
    request: Option<SourceRequest>,
    pipeline: LivePipeline,
    recorder: Option<Recorder>,
    /// The running recording's write-through journal (see [`super::journal`]).
    journal: Option<super::journal::Journal>,
    /// The live calibration buffer's readings as a cloud (raw, µT).
    pub cloud: PointCloud,
    cloud_seen: Option<u64>,
    /// Whether the serial console is shown.
    pub show_console: bool,
    /// Whether the simulated device's settings window is shown.
    pub show_sim_settings: bool,
    /// The simulated device's settings being edited in the UI (applied on reconnect).
    pub sim_edit: SimDeviceConfig,
    recordings: u32,
    /// A note for the user (recording full, …).
    pub note: Option<String>,
    /// App time of the last step, seconds.
    last_now_secs: f64,
    /// The latest Send Cal (waiting or its result).
    send_cal: Option<SendCal>,
}

impl LiveSession {
    /// A session on `source` with a pipeline whose assumed rate is the source's nominal rate.
    pub fn new(source: Box<dyn LiveSource>) -> Self {
        Self::with_options(source, &PipelineOptions::default())
    }

    /// A session on `source` with these pipeline options (the assumed rate, when not set, is
    /// the source's nominal rate): shorter histories for tests and soak runs.
    pub fn with_options(source: Box<dyn LiveSource>, options: &PipelineOptions) -> Self {
        let pipeline = LivePipeline::new(PipelineOptions {
            assumed_rate_hz: options.assumed_rate_hz.or_else(|| source.nominal_rate_hz()),
            ..options.clone()
        });
        let sim_edit = source
            .as_sim()
            .map_or_else(SimDeviceConfig::default, |s| s.config().clone());
        Self {
            source,
            request: None,
            pipeline,
            recorder: None,
            journal: None,
            cloud: PointCloud::default(),
            cloud_seen: None,
            show_console: false,
            show_sim_settings: false,
            sim_edit,
            recordings: 0,
            note: None,
            last_now_secs: 0.0,
            send_cal: None,
        }
    }

    /// A session on the simulated device.
    pub fn connect_sim(config: &SimDeviceConfig) -> Self {
        let mut session = Self::new(Box::new(SimDevice::new(config)));
        session.request = Some(SourceRequest::Sim(config.clone()));
        session
    }

    /// Open `request` (see [`super::open_source`]) in a new session.
    ///
    /// # Errors
    /// The source's reason when it cannot be opened.
    pub fn open(request: &SourceRequest) -> Result<Self, String> {
        let mut session = Self::new(super::open_source(request)?);
        session.request = Some(request.clone());
        Ok(session)
    }

    /// Reopen the last source in this session (after an unplug or a disconnect): samples,
    /// calibration buffer, console and a running recording carry on.
    ///
    /// # Errors
    /// When the session has no request to reopen, or the source cannot be opened.
    pub fn reconnect(&mut self) -> Result<(), String> {
        let request = self
            .request
            .clone()
            .ok_or_else(|| "this source cannot be reopened".to_owned())?;
        self.source.disconnect("reconnecting");
        self.source = super::reopen_source(&request)?;
        self.note = Some(format!("Reconnected to {}.", request.describe()));
        Ok(())
    }

    /// Calibrate the gyro and accelerometer the live orientation uses (`None`: raw); Send Cal
    /// sends its biases.
    pub fn set_imu_correction(
        &mut self,
        correction: Option<imulab_core::calibration::imu::ImuCorrection>,
    ) {
        self.pipeline.set_imu_correction(correction);
    }

    /// The gyro and accelerometer calibration the live orientation uses, if any.
    pub fn imu_correction(&self) -> Option<&imulab_core::calibration::imu::ImuCorrection> {
        self.pipeline.filters().imu_correction()
    }

    /// Use this calibration for the live orientation (and Send Cal) instead of the live fit;
    /// `None` goes back to the live fit.
    pub fn set_fixed_calibration(
        &mut self,
        calibration: Option<imulab_core::calibration::MagCalibration>,
    ) {
        self.pipeline.set_fixed_calibration(calibration);
    }

    /// The earth frame x-IMU3 orientations are read in (the Connect menu's setting; the app
    /// passes it every frame, so a change applies at once).
    pub fn set_ximu3_earth_frame(&mut self, frame: imulab_core::filter::EarthFrame) {
        self.pipeline.set_ximu3_earth_frame(frame);
    }

    /// Run the filters of `choice` on the live samples (see
    /// [`super::LivePipeline::set_filters`]: parameter edits keep the filters' state).
    pub fn set_filters(&mut self, choice: &crate::orientation::FilterChoice) {
        self.pipeline.set_filters(choice);
    }

    /// The ghost filters' latest orientations (`earth_from_body` NED).
    pub fn ghosts(&self) -> Vec<UnitQuaternion<f64>> {
        self.pipeline.ghosts()
    }

    /// What this session opened, if known.
    pub fn request(&self) -> Option<&SourceRequest> {
        self.request.as_ref()
    }

    /// Poll the source and run the pipeline; `now_secs` is the app's clock, seconds.
    pub fn step(&mut self, now_secs: f64) {
        self.last_now_secs = now_secs;
        let bytes = self.source.poll(now_secs);
        let new = self.pipeline.feed(&bytes, now_secs);
        if let Some(rec) = &mut self.recorder
            && (new > 0 || !self.pipeline.new_orientations().is_empty())
            && !(rec.extend(self.pipeline.newest(new).map(|s| &s.sample))
                && rec.extend_orientations(self.pipeline.new_orientations()))
        {
            self.note = Some(format!(
                "Recording full ({} samples): later samples are not recorded. Stop and save it.",
                rec.len()
            ));
        }
        if let (Some(rec), Some(journal)) = (&self.recorder, &mut self.journal) {
            journal.step(
                rec,
                self.pipeline.calibration_in_force(),
                now_secs,
                crate::platform::unix_time_ms(),
            );
            if let Some(e) = journal.error()
                && self.note.is_none()
            {
                self.note = Some(format!(
                    "The recording runs, but is not kept safe against a crash: {e}"
                ));
            }
        }
        if let Some(send_cal) = &mut self.send_cal {
            send_cal.step(self.source.as_mut(), &self.pipeline, now_secs);
        }
        let generation = self.pipeline.buffer_generation();
        if self.cloud_seen != Some(generation) {
            self.cloud_seen = Some(generation);
            self.cloud.set_points(
                self.pipeline
                    .buffer()
                    .points()
                    .iter()
                    .map(convert::vec_to_glam)
                    .collect(),
            );
        }
    }

    /// Handle a UI request; returns the file to save (the CSV and its sidecar) when a recording
    /// stops.
    /// [`LiveAction::ConnectSim`] and [`LiveAction::Close`] are the app's (they replace or drop
    /// the session) and are ignored here.
    pub fn handle(&mut self, action: &LiveAction) -> Option<crate::saved_session::CsvWithSidecar> {
        match action {
            LiveAction::Disconnect => self.source.disconnect("disconnected by the user"),
            LiveAction::StartRecording => {
                self.recorder = Some(Recorder::new());
                self.journal = None;
                self.note = None;
            }
            LiveAction::StopRecording => {
                let rec = self.recorder.take()?;
                // Stopped and saved normally: no journal is left behind.
                if let Some(journal) = self.journal.take() {
                    journal.finish();
                }
                self.recordings += 1;
                let file_name = format!("imulab-live-{}.csv", self.recordings);
                let sidecar = rec.sidecar(
                    &file_name,
                    &self.source.name(),
                    self.pipeline.calibration_in_force(),
                    &self.pipeline,
                );
                self.note = Some(
                    if rec.samples().is_empty() && !rec.orientations().is_empty() {
                        format!("Recorded {} device orientations.", rec.len())
                    } else {
                        format!("Recorded {} samples.", rec.len())
                    },
                );
                return Some(crate::saved_session::CsvWithSidecar {
                    file_name,
                    csv: rec.to_bytes(),
                    sidecar,
                });
            }
            LiveAction::ToggleConsole => self.show_console = !self.show_console,
            LiveAction::ClearConsole => self.pipeline.clear_console(),
            LiveAction::Reconnect => {
                if let Err(reason) = self.reconnect() {
                    self.note = Some(format!("Cannot reconnect: {reason}"));
                }
            }
            LiveAction::SendCal => self.send_cal(),
            LiveAction::ConnectSim(_) | LiveAction::Connect(_) | LiveAction::Close => {}
        }
        None
    }

    /// Write the running recording through to `store` from now on (call right after
    /// [`LiveAction::StartRecording`]; the app does, with its platform's store). Without a
    /// running recording the store is dropped unused.
    pub fn attach_journal(&mut self, store: Box<dyn super::journal::JournalStore>) {
        if self.recorder.is_some() {
            self.journal = Some(super::journal::Journal::new(
                store,
                &self.source.name(),
                crate::platform::unix_time_ms(),
            ));
        }
    }

    /// Write everything recorded so far through to the journal now (the app calls it when it
    /// exits; tests call it instead of waiting for the next flush).
    pub fn flush_journal(&mut self) {
        if let (Some(rec), Some(journal)) = (&self.recorder, &mut self.journal) {
            journal.flush(
                rec,
                self.pipeline.calibration_in_force(),
                crate::platform::unix_time_ms(),
            );
        }
    }

    /// Show `note` in the live panel (where a saved recording went, or why it failed).
    pub fn set_note(&mut self, note: String) {
        self.note = Some(note);
    }

    /// The running recording's journal, if any.
    pub fn journal(&self) -> Option<&super::journal::Journal> {
        self.journal.as_ref()
    }

    /// Send the calibration in force (the fixed one if the app set one, else the live fit) as
    /// `MotionCal`'s packet and wait for the echo (see [`super::SendCal`]); the result shows
    /// in [`Self::send_cal`] and the status. Without a calibration yet, or with one the
    /// packet's `f32` cannot carry (NaN, ±inf, `|x| > f32::MAX`), it is "not confirmed" with
    /// that reason and nothing is written, never a silent no-op.
    pub fn send_cal(&mut self) {
        let now = self.last_now_secs;
        let imu = self.imu_correction().copied();
        self.send_cal = Some(match self.pipeline.calibration_in_force() {
            Some(cal) => match super::packet_for(cal) {
                Ok(packet) => SendCal::start(
                    super::sendcal::with_imu_offsets(packet, imu.as_ref()),
                    self.source.as_mut(),
                    &self.pipeline,
                    now,
                    SendCalOptions::default(),
                ),
                // A value beyond the packet's f32: refused, nothing written.
                Err(reason) => SendCal::failed(&reason, now),
            },
            None => SendCal::failed(
                "no calibration yet: tumble the device until the live fit is accepted",
                now,
            ),
        });
    }

    /// The latest Send Cal, if any.
    pub fn send_cal_result(&self) -> Option<&SendCal> {
        self.send_cal.as_ref()
    }

    /// The source.
    pub fn source(&self) -> &dyn LiveSource {
        self.source.as_ref()
    }

    /// The pipeline.
    pub fn pipeline(&self) -> &LivePipeline {
        &self.pipeline
    }

    /// The running recording, if any.
    pub fn recorder(&self) -> Option<&Recorder> {
        self.recorder.as_ref()
    }

    /// Whether the source is connecting or streaming.
    pub fn is_connected(&self) -> bool {
        matches!(
            self.source.state(),
            SourceState::Connecting | SourceState::Streaming
        )
    }

    /// The latest fused orientation, `earth_from_body` (NED).
    pub fn earth_from_body(&self) -> UnitQuaternion<f64> {
        self.pipeline.earth_from_body()
    }

    /// The latest magnetometer reading (raw, µT), for the cloud's highlight.
    pub fn mag_ut(&self) -> Option<Vector3<f64>> {
        self.pipeline.latest_mag_ut()
    }

    /// What the readouts show while live.
    pub fn readout_input(&self) -> ReadoutInput {
        let latest = self.pipeline.latest();
        ReadoutInput {
            earth_from_body: self.earth_from_body(),
            sample_index: self
                .pipeline
                .samples_total()
                .checked_sub(1)
                .and_then(|i| usize::try_from(i).ok()),
            has_gyro: latest.is_none_or(|s| s.sample.gyro_rad_per_s.is_some()),
            filter_fraction: 1.0,
            sample: latest.map(|s| s.sample),
            mag_ut: self.mag_ut(),
            // Every live protocol's magnetometer is in µT (or scaled to it).
            mag_unit: "µT",
            heading_from_mag: self.mag_ut().is_some(),
        }
    }

    /// One line for the status bar: state, measured rate, samples, format.
    pub fn status_line(&self) -> String {
        let rate = self
            .pipeline
            .measured_rate_hz()
            .map_or_else(|| "– Hz".to_owned(), |r| format!("{r:.0} Hz"));
        let format = match self.pipeline.format() {
            Some(FormatKind::MotionCal) if self.pipeline.raw_lines_are_si() => {
                "MotionCal (Raw: with decimals: read as m/s², °/s, µT)"
            }
            Some(FormatKind::MotionCal) => "MotionCal",
            Some(FormatKind::XioCsv) => "x-io CSV",
            Some(FormatKind::GenericCsv) => "CSV",
            Some(FormatKind::MagXyz) => "x,y,z",
            Some(FormatKind::XImu3Ascii) => "x-IMU3 ASCII",
            Some(FormatKind::AdafruitAhrs) => "Adafruit AHRS (orientation only)",
            None => "detecting format",
        };
        // Lines without timestamps are timed at this rate (measured, unless fixed).
        let timing = self
            .pipeline
            .timing_rate_hz()
            .map_or_else(String::new, |r| format!(" · timed at {r:.0} Hz"));
        format!(
            "{} · {} · {rate} · {} samples · {format}{timing}",
            self.source.name(),
            self.source.state().label(),
            self.pipeline.samples_total()
        )
    }

    /// The live part of the bridge status.
    pub fn status(&self) -> LiveStatus {
        let cal = self.pipeline.live_calibration();
        LiveStatus {
            source: self.source.name(),
            state: self.source.state(),
            samples: self.pipeline.samples_total(),
            rate_hz: self.pipeline.measured_rate_hz(),
            quaternion_wxyz: imulab_core::rotation::quat_to_wxyz(
                &imulab_core::rotation::canonical(&self.earth_from_body()),
            ),
            buffer_points: self.pipeline.buffer().points().len(),
            hard_iron_ut: cal.map(|c| [c.hard_iron.x, c.hard_iron.y, c.hard_iron.z]),
            fit_error_percent: cal.map(|c| c.fit_error_percent),
            unknown_lines: self.pipeline.unknown_lines(),
            recording_samples: self.recorder.as_ref().map(Recorder::len),
            journal_samples: self.journal.as_ref().map(super::journal::Journal::written),
            journal_error: self
                .journal
                .as_ref()
                .and_then(|j| j.error().map(str::to_owned)),
            send_cal: self.send_cal.as_ref().map(SendCal::status),
            baud_hint: self.baud_hint(),
            orientation_source: match self.pipeline.shown_orientation() {
                super::ShownOrientation::None => "none",
                super::ShownOrientation::Fused => "fused",
                super::ShownOrientation::Device(_) => "device",
            },
            device_orientations: self.pipeline.device_orientations_total(),
        }
    }
}
