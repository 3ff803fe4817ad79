//! Orientation of a whole recording, computed progressively so a large file never blocks a frame.
//!
//! Runs the core filter sample by sample and keeps `earth_from_body` (NED) for every sample;
//! playback then only indexes into the result.

use imulab_core::formats::ImuSample;
use nalgebra::UnitQuaternion;

/// Largest time step fed to the filter, seconds; longer gaps (pauses in a log) are clamped so
/// the gyro integration does not jump.
const MAX_DT_SECS: f64 = 0.1;

/// Progressive orientation estimate over a recording.
pub struct OrientationJob {
    filter: Filter,
    earth_from_body: Vec<UnitQuaternion<f64>>,
    total: usize,
    has_gyro: bool,
}

impl OrientationJob {
    /// Prepare a job over `samples` (nothing is computed until [`Self::step`]).
    pub fn new(samples: &[ImuSample]) -> Self {
        Self {
            filter: Filter::new(),
            earth_from_body: Vec::with_capacity(samples.len()),
            total: samples.len(),
            has_gyro: samples.iter().any(|s| s.gyro_rad_per_s.is_some()),
        }
    }

    /// Process up to `budget` more samples. `samples` must be the slice given to [`Self::new`].
    pub fn step(&mut self, samples: &[ImuSample], budget: usize) {
        let start = self.earth_from_body.len();
        let end = (start + budget).min(self.total).min(samples.len());
        for i in start..end {
            let dt_secs = if i == 0 {
                0.0
            } else {
                (samples[i].time_secs - samples[i - 1].time_secs).clamp(0.0, MAX_DT_SECS)
            };
            let q = self.filter.update(&samples[i], dt_secs);
            self.earth_from_body.push(q);
        }
    }

    /// Whether every sample has an orientation.
    pub fn is_done(&self) -> bool {
        self.earth_from_body.len() >= self.total
    }

    /// Fraction of samples processed, 0..=1.
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            self.earth_from_body.len() as f64 / self.total as f64
        }
    }

    /// Whether the recording has a gyroscope (without one the orientation stays identity).
    pub fn has_gyro(&self) -> bool {
        self.has_gyro
    }

    /// `earth_from_body` at sample `index`, or at the last computed sample if the job has not
    /// reached it yet; identity for an empty recording.
    pub fn earth_from_body(&self, index: usize) -> UnitQuaternion<f64> {
        self.earth_from_body
            .get(index)
            .or_else(|| self.earth_from_body.last())
            .copied()
            .unwrap_or_else(UnitQuaternion::identity)
    }
}

/// The filter behind the job.
struct Filter {
    earth_from_body: UnitQuaternion<f64>,
}

impl Filter {
    fn new() -> Self {
        Self {
            earth_from_body: UnitQuaternion::identity(),
        }
    }

    fn update(&mut self, sample: &ImuSample, dt_secs: f64) -> UnitQuaternion<f64> {
        if let Some(gyro) = sample.gyro_rad_per_s {
            self.earth_from_body *= UnitQuaternion::from_scaled_axis(gyro * dt_secs);
        }
        self.earth_from_body
    }
}
