//! Per-sensor statistics: count, minimum, maximum and mean per axis, and the mean norm.

use nalgebra::Vector3;

use crate::formats::ImuSample;

/// Per-axis statistics of one sensor, in the unit named by the field holding it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AxisStats {
    /// Samples with this sensor.
    pub count: u64,
    /// Minimum per axis `[x, y, z]`.
    pub min: [f64; 3],
    /// Maximum per axis.
    pub max: [f64; 3],
    /// Mean per axis.
    pub mean: [f64; 3],
    /// Mean of the vector norm.
    pub mean_norm: f64,
}

/// Statistics per sensor; the unit is in the key.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SensorStats {
    /// Gyroscope, rad/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gyro_rad_per_s: Option<AxisStats>,
    /// Accelerometer (specific force), m/s².
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_m_per_s2: Option<AxisStats>,
    /// Magnetometer, µT (when its unit is known).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mag_ut: Option<AxisStats>,
    /// Magnetometer in unscaled counts (when its unit is unknown).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mag_counts: Option<AxisStats>,
}

/// Running min/max/mean of one sensor.
#[derive(Clone, Copy, Debug)]
pub(super) struct StatsCounter {
    count: u64,
    min: [f64; 3],
    max: [f64; 3],
    sum: [f64; 3],
    norm_sum: f64,
}

impl Default for StatsCounter {
    fn default() -> Self {
        Self {
            count: 0,
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
            sum: [0.0; 3],
            norm_sum: 0.0,
        }
    }
}

impl StatsCounter {
    #[inline]
    pub(super) fn add(&mut self, v: Option<Vector3<f64>>) {
        let Some(v) = v else { return };
        self.count += 1;
        for (((lo, hi), total), x) in self
            .min
            .iter_mut()
            .zip(&mut self.max)
            .zip(&mut self.sum)
            .zip(v.iter())
        {
            *lo = lo.min(*x);
            *hi = hi.max(*x);
            *total += x;
        }
        self.norm_sum += v.norm();
    }

    pub(super) fn finish(&self) -> Option<AxisStats> {
        let count = self.count;
        (count > 0).then(|| AxisStats {
            count,
            min: self.min,
            max: self.max,
            mean: self.sum.map(|x| x / count as f64),
            mean_norm: self.norm_sum / count as f64,
        })
    }
}

/// The statistics of one sensor over a whole recording.
pub(super) fn stats(
    samples: &[ImuSample],
    get: impl Fn(&ImuSample) -> Option<Vector3<f64>>,
) -> Option<AxisStats> {
    let mut counter = StatsCounter::default();
    for s in samples {
        counter.add(get(s));
    }
    counter.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sensors_statistics_are_its_min_max_and_means() {
        let mut c = StatsCounter::default();
        c.add(Some(Vector3::new(1.0, -2.0, 2.0)));
        c.add(None);
        c.add(Some(Vector3::new(3.0, -6.0, 6.0)));
        let s = c.finish().expect("two readings");
        assert_eq!(s.count, 2);
        // Small integers and their halves: exact in f64.
        let bits = |v: [f64; 3]| v.map(f64::to_bits);
        assert_eq!(bits(s.min), bits([1.0, -6.0, 2.0]));
        assert_eq!(bits(s.max), bits([3.0, -2.0, 6.0]));
        assert_eq!(bits(s.mean), bits([2.0, -4.0, 4.0]));
        // Norms 3 and 9.
        assert!((s.mean_norm - 6.0).abs() < 1e-12, "{}", s.mean_norm);
        assert!(StatsCounter::default().finish().is_none());
    }
}
