//! A loaded recording with everything derived from it: relative times, the orientation of every
//! sample (computed progressively) and the magnetometer point cloud.

use imulab_core::calibration::MagCalibration;
use imulab_core::calibration::imu::ImuCorrection;
use imulab_core::formats::{ImuSample, Recording};
use nalgebra::UnitQuaternion;

use crate::convert;
use crate::orientation::{FilterChoice, OrientationJob};
use crate::render::PointCloud;

/// Samples run through the orientation filter per frame (a few ms in a release build; the
/// filter costs well under 100 ns a sample).
pub const FILTER_SAMPLES_PER_FRAME: usize = 50_000;

/// A loaded recording and its derived data.
pub struct LoadedRecording {
    /// File name shown to the user.
    pub name: String,
    /// The parsed recording.
    pub recording: Recording,
    /// Time of the first sample on the recording's clock, seconds.
    pub start_secs: f64,
    /// Last minus first sample time, seconds.
    pub duration_secs: f64,
    /// Estimated sample rate, Hz.
    pub rate_hz: Option<f64>,
    /// Orientation of every sample.
    pub orientation: OrientationJob,
    /// All magnetometer samples, µT, body frame.
    pub cloud: PointCloud,
    /// The magnetometer calibration the orientation is computed with (`None`: raw readings).
    pub mag_calibration: Option<MagCalibration>,
    /// The gyro and accelerometer calibration the orientation is computed with (`None`: raw
    /// readings; the Calibrate mode's guided page sets it).
    pub imu_correction: Option<ImuCorrection>,
    /// A reference orientation beside the recording and the filters' scores against it.
    pub reference: Option<crate::reference::ReferenceTrack>,
    /// The recording's true gyro bias, body frame, rad/s, when it is known (the embedded demo,
    /// which is simulated); `None` for recordings of real sensors. The filter panel draws it
    /// beside the filters' bias estimates.
    pub true_gyro_bias_rad_per_s: Option<[f64; 3]>,
}

impl LoadedRecording {
    /// Wrap a freshly parsed recording; `generation` distinguishes its point cloud from the
    /// previous one.
    pub fn new(name: String, recording: Recording, generation: u64) -> Self {
        let samples = &recording.samples;
        let start_secs = samples.first().map_or(0.0, |s| s.time_secs);
        let end_secs = samples.last().map_or(0.0, |s| s.time_secs);
        let duration_secs = (end_secs - start_secs).max(0.0);
        let rate_hz = recording.rate_hz();
        let mag_is_scaled = recording.mag_is_scaled();
        let points_ut = samples
            .iter()
            .filter_map(|s| s.mag_ut.as_ref().map(convert::vec_to_glam))
            .collect();
        let orientation = OrientationJob::configured(
            samples,
            &recording.orientations,
            None,
            &FilterChoice::default(),
        );
        Self {
            name,
            recording,
            start_secs,
            duration_secs,
            rate_hz,
            orientation,
            cloud: PointCloud {
                points_ut,
                generation,
                counts: !mag_is_scaled,
                ..PointCloud::default()
            },
            mag_calibration: None,
            imu_correction: None,
            reference: None,
            true_gyro_bias_rad_per_s: None,
        }
    }

    /// Use `calibration` (or none) for the magnetometer from now on: the orientation of every
    /// sample is recomputed progressively with the corrected readings.
    pub fn set_mag_calibration(&mut self, calibration: Option<MagCalibration>) {
        self.orientation = OrientationJob::configured(
            &self.recording.samples,
            &self.recording.orientations,
            calibration.clone(),
            self.orientation.choice(),
        )
        .with_imu_correction(self.imu_correction);
        self.mag_calibration = calibration;
        if let Some(r) = &mut self.reference {
            r.reset();
        }
    }

    /// Run the filters of `choice` (recomputed progressively from the first sample when it
    /// differs from the current one; a no-op otherwise).
    pub fn set_filters(&mut self, choice: &FilterChoice) {
        if self.orientation.choice() == choice {
            return;
        }
        self.orientation = OrientationJob::configured(
            &self.recording.samples,
            &self.recording.orientations,
            self.mag_calibration.clone(),
            choice,
        )
        .with_imu_correction(self.imu_correction);
        if let Some(r) = &mut self.reference {
            r.reset();
        }
    }

    /// Use `correction` (or none) for the gyro and accelerometer from now on: the orientation
    /// of every sample is recomputed progressively with the calibrated readings.
    pub fn set_imu_correction(&mut self, correction: Option<ImuCorrection>) {
        self.imu_correction = correction;
        self.orientation = OrientationJob::configured(
            &self.recording.samples,
            &self.recording.orientations,
            self.mag_calibration.clone(),
            self.orientation.choice(),
        )
        .with_imu_correction(correction);
        if let Some(r) = &mut self.reference {
            r.reset();
        }
    }

    /// The ghost filters' orientations at playback time `time_secs`.
    pub fn ghosts_at(&self, time_secs: f64) -> Vec<UnitQuaternion<f32>> {
        self.orientation.ghosts_at(self.index_at(time_secs))
    }

    /// The samples.
    pub fn samples(&self) -> &[ImuSample] {
        &self.recording.samples
    }

    /// Run the orientation filter a frame's worth further.
    pub fn step_orientation(&mut self) {
        if !self.orientation.is_done() {
            self.orientation
                .step(&self.recording.samples, FILTER_SAMPLES_PER_FRAME);
        }
        if let Some(r) = &mut self.reference {
            r.update(&self.orientation);
        }
    }

    /// Use `bytes` (a reference file: BROAD's truth, an orientation CSV) as the reference of
    /// this recording; the error is one line for the user.
    pub fn load_reference(&mut self, name: &str, bytes: &[u8]) -> Result<(), String> {
        let track = crate::reference::ReferenceTrack::from_bytes(name, bytes, self.samples())?;
        self.set_reference(Some(track));
        Ok(())
    }

    /// Set (or drop) the reference; the scores start from the estimates computed so far.
    pub fn set_reference(&mut self, reference: Option<crate::reference::ReferenceTrack>) {
        self.reference = reference;
        if let Some(r) = &mut self.reference {
            r.update(&self.orientation);
        }
    }

    /// Index of the sample at playback time `time_secs` (the last sample at or before it).
    pub fn index_at(&self, time_secs: f64) -> usize {
        let t = self.start_secs + time_secs;
        let after = self.samples().partition_point(|s| s.time_secs <= t);
        after.saturating_sub(1)
    }

    /// Playback time of sample `index`, seconds from the start.
    pub fn time_of(&self, index: usize) -> f64 {
        self.samples()
            .get(index)
            .map_or(0.0, |s| s.time_secs - self.start_secs)
    }

    /// `earth_from_body` (NED) at playback time `time_secs`.
    pub fn earth_from_body_at(&self, time_secs: f64) -> UnitQuaternion<f64> {
        self.orientation.earth_from_body(self.index_at(time_secs))
    }

    /// The most recent magnetometer reading at or before playback time `time_secs`, µT.
    pub fn mag_at(&self, time_secs: f64) -> Option<nalgebra::Vector3<f64>> {
        let index = self.index_at(time_secs);
        self.samples()
            .get(..=index)?
            .iter()
            .rev()
            .take(1000)
            .find_map(|s| s.mag_ut)
    }
}
