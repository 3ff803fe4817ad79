//! The guided fit's helper on the still intervals: the sensors' noise.

use nalgebra::Vector3;

use super::{NoiseEstimate, StillInterval, rate_hz};
use crate::formats::ImuSample;

/// The white-noise densities from the spread of the readings about each still interval's
/// mean, and the gyro bias's random walk from how the still intervals' mean rates wander.
pub(super) fn noise_estimate(
    recordings: &[&[ImuSample]],
    intervals: &[StillInterval],
    interval_bias: &[Vector3<f64>],
) -> NoiseEstimate {
    let rates: Vec<f64> = recordings
        .iter()
        .map(|r| rate_hz(r).unwrap_or(f64::NAN))
        .collect();
    // From consecutive differences (variance 2σ² for white noise), which the slow motion at
    // the edges of a still interval, where the turns fade in and out, hardly adds to; N² = σ²·dt.
    let density = |read: &dyn Fn(&ImuSample) -> Option<Vector3<f64>>| {
        let (mut sum, mut count) = (0.0, 0usize);
        for iv in intervals {
            let v: Vec<Vector3<f64>> = recordings[iv.recording][iv.start..iv.end]
                .iter()
                .filter_map(read)
                .filter(|v| v.iter().all(|x| x.is_finite()))
                .collect();
            let dt = 1.0 / rates[iv.recording];
            for w in v.windows(2) {
                sum += 0.5 * (w[1] - w[0]).norm_squared() * dt;
                count += 3;
            }
        }
        if count > 0 {
            (sum / count as f64).sqrt()
        } else {
            f64::NAN
        }
    };
    let gyro = density(&|s| s.gyro_rad_per_s);
    let accel = density(&|s| s.accel_m_per_s2);
    // Consecutive intervals' mean rates differ by the walk over the time between them
    // (variance walk²·Δt per axis) and by the means' own noise (N²/length each).
    let (mut walk2, mut pairs) = (0.0, 0usize);
    for k in 1..intervals.len() {
        let (a, b) = (&intervals[k - 1], &intervals[k]);
        if a.recording != b.recording {
            continue;
        }
        let s = recordings[a.recording];
        let centre = |iv: &StillInterval| {
            0.5 * (s[iv.start].time_secs + s[iv.end.saturating_sub(1)].time_secs)
        };
        let length = |iv: &StillInterval| {
            (s[iv.end.saturating_sub(1)].time_secs - s[iv.start].time_secs).max(1e-9)
        };
        let dt = centre(b) - centre(a);
        if !(dt.is_finite() && dt > 0.0) {
            continue;
        }
        let d2 = (interval_bias[k] - interval_bias[k - 1]).norm_squared() / 3.0;
        let own = gyro * gyro * (1.0 / length(a) + 1.0 / length(b));
        walk2 += (d2 - own).max(0.0) / dt;
        pairs += 1;
    }
    NoiseEstimate {
        gyro_noise_density_rad_per_s_sqrt_hz: gyro,
        accel_noise_density_m_per_s2_sqrt_hz: accel,
        gyro_bias_walk_rad_per_s_sqrt_s: if pairs > 0 {
            (walk2 / pairs as f64).sqrt()
        } else {
            f64::NAN
        },
        rate_hz: rates.first().copied().unwrap_or(f64::NAN),
    }
}
