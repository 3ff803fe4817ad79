//! Sample-and-hold detection: a sensor whose reading repeats exactly in most samples updates
//! slower than the stream, and its true rate is its number of updates over the duration.

use nalgebra::Vector3;

/// A sensor whose reading repeats exactly in at least this fraction of samples is
/// sample-and-hold (it updates slower than the stream).
const HOLD_FRACTION: f64 = 0.5;

/// Sample-and-hold analysis of one sensor.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct HoldInfo {
    /// Fraction of samples whose reading repeats the previous one exactly.
    pub repeated_fraction: f64,
    /// True when the sensor updates slower than the stream and its value is held
    /// (repeated fraction ≥ 0.5: it updates at most every other sample on average; at least
    /// 20 samples and 3 distinct values).
    pub sample_and_hold: bool,
    /// Number of distinct updates (value changes, plus the first reading).
    pub updates: u64,
    /// Rate of updates, Hz (`updates` over the duration); for a held sensor its true rate.
    pub effective_rate_hz: Option<f64>,
}

/// Sample-and-hold analysis per sensor (`None` where the sensor is absent).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct HoldReport {
    /// Gyroscope.
    pub gyro: Option<HoldInfo>,
    /// Accelerometer.
    pub accel: Option<HoldInfo>,
    /// Magnetometer.
    pub mag: Option<HoldInfo>,
}

/// Running sample-and-hold counters of one sensor.
#[derive(Debug, Default)]
pub(super) struct HoldCounter {
    prev: Option<Vector3<f64>>,
    present: u64,
    repeats: u64,
    updates: u64,
}

impl HoldCounter {
    #[inline]
    pub(super) fn add(&mut self, v: Option<Vector3<f64>>) {
        let Some(v) = v else { return };
        self.present += 1;
        if self.prev == Some(v) {
            self.repeats += 1;
        } else {
            self.updates += 1;
        }
        self.prev = Some(v);
    }

    pub(super) fn finish(&self, duration: Option<f64>) -> Option<HoldInfo> {
        if self.present == 0 {
            return None;
        }
        let repeated_fraction = self.repeats as f64 / self.present as f64;
        let effective_rate_hz = duration
            .filter(|d| *d > 0.0)
            .map(|d| self.updates as f64 / d);
        Some(HoldInfo {
            repeated_fraction,
            // A constant reading (a dead sensor) or a handful of samples is not
            // sample-and-hold.
            sample_and_hold: repeated_fraction >= HOLD_FRACTION
                && self.updates >= 3
                && self.present >= 20,
            updates: self.updates,
            effective_rate_hz,
        })
    }
}
