//! Orientation of a whole recording, computed progressively so a large file never blocks a frame.
//!
//! Runs the core filter sample by sample and keeps `earth_from_body` (NED) for every sample;
//! playback then only indexes into the result.

use imulab_core::calibration::MagCalibration;
use imulab_core::filter::{Mahony, OrientationFilter as _};
use imulab_core::formats::ImuSample;
use nalgebra::{UnitQuaternion, Vector3};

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
        Self::with_mag_calibration(samples, None)
    }

    /// Like [`Self::new`], with each magnetometer reading corrected by `mag_calibration`
    /// (`m_cal = soft_iron · (m_raw − hard_iron)`, µT) before the filter sees it.
    pub fn with_mag_calibration(
        samples: &[ImuSample],
        mag_calibration: Option<MagCalibration>,
    ) -> Self {
        Self {
            filter: Filter::new(mag_calibration),
            earth_from_body: Vec::with_capacity(samples.len()),
            total: samples.len(),
            has_gyro: samples.iter().any(|s| s.gyro_rad_per_s.is_some()),
        }
    }

    /// Process up to `budget` more samples. `samples` must be the slice given to [`Self::new`].
    pub fn step(&mut self, samples: &[ImuSample], budget: usize) {
        let start = self.earth_from_body.len();
        let end = (start + budget).min(self.total).min(samples.len());
        for sample in &samples[start..end] {
            let q = self.filter.update(sample);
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

/// The filter behind the job: the core Mahony filter with its default gains, fed the time
/// difference of consecutive finite timestamps (as `imulab_core::filter::run_filter` does).
struct Filter {
    mahony: Mahony,
    prev_time_secs: Option<f64>,
    mag_calibration: Option<MagCalibration>,
}

impl Filter {
    fn new(mag_calibration: Option<MagCalibration>) -> Self {
        Self {
            mahony: Mahony::default(),
            prev_time_secs: None,
            mag_calibration,
        }
    }

    fn update(&mut self, sample: &ImuSample) -> UnitQuaternion<f64> {
        let dt_secs = self.prev_time_secs.map_or(0.0, |t| sample.time_secs - t);
        self.mahony.update(
            dt_secs,
            sample.gyro_rad_per_s.unwrap_or_else(Vector3::zeros),
            sample.accel_m_per_s2,
            match &self.mag_calibration {
                Some(cal) => sample.mag_ut.map(|m| cal.apply(&m)),
                None => sample.mag_ut,
            },
        );
        if sample.time_secs.is_finite() {
            self.prev_time_secs = Some(sample.time_secs);
        }
        self.mahony.earth_from_body()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imulab_core::filter::run_filter;

    #[test]
    fn progressive_steps_match_one_pass_of_the_core_filter() {
        let output = imulab_core::sim::simulate(&imulab_core::sim::demo_config()).expect("sim");
        let samples: Vec<ImuSample> = output.samples.iter().take(3000).copied().collect();
        let expected = run_filter(&mut Mahony::default(), &samples);
        let mut job = OrientationJob::new(&samples);
        while !job.is_done() {
            job.step(&samples, 700);
        }
        for (i, q) in expected.iter().enumerate() {
            assert!(job.earth_from_body(i).angle_to(q) < 1e-12, "sample {i}");
        }
    }
}
