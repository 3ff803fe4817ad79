//! The guided fit's helpers on the still intervals: the gyro bias line the turns are
//! integrated with, and the sensors' noise.

use nalgebra::Vector3;

use super::{NoiseEstimate, StillInterval, rate_hz};
use crate::formats::ImuSample;

/// A bias line: the mean time, the mean rate there and the slope.
type BiasLine = (f64, Vector3<f64>, Vector3<f64>);

/// Each still interval's bias on the straight line in time fitted, per recording, to the
/// intervals' mean rates weighted by their lengths (the interval's own mean where a recording
/// has a single interval or no spread in time).
pub(super) fn bias_trend(
    recordings: &[&[ImuSample]],
    intervals: &[StillInterval],
    interval_mean: &[Vector3<f64>],
) -> Vec<Vector3<f64>> {
    let centre = |iv: &StillInterval| {
        let s = recordings[iv.recording];
        0.5 * (s[iv.start].time_secs + s[iv.end.saturating_sub(1)].time_secs)
    };
    let fits: Vec<Option<BiasLine>> = (0..recordings.len())
        .map(|rec| {
            let mine: Vec<(f64, f64, Vector3<f64>)> = intervals
                .iter()
                .zip(interval_mean)
                .filter(|(iv, _)| iv.recording == rec)
                .map(|(iv, m)| ((iv.end - iv.start) as f64, centre(iv), *m))
                .collect();
            let w: f64 = mine.iter().map(|x| x.0).sum();
            let t_mean = mine.iter().map(|x| x.0 * x.1).sum::<f64>() / w;
            let m_mean = mine.iter().map(|x| x.2 * x.0).sum::<Vector3<f64>>() / w;
            let stt: f64 = mine.iter().map(|x| x.0 * (x.1 - t_mean).powi(2)).sum();
            let stm: Vector3<f64> = mine
                .iter()
                .map(|x| (x.2 - m_mean) * (x.0 * (x.1 - t_mean)))
                .sum();
            (mine.len() >= 2
                && stt.is_finite()
                && stt > 0.0
                && m_mean.iter().all(|v| v.is_finite()))
            .then(|| (t_mean, m_mean, stm / stt))
        })
        .collect();
    intervals
        .iter()
        .zip(interval_mean)
        .map(|(iv, own)| match fits[iv.recording] {
            Some((t_mean, m_mean, slope)) => m_mean + slope * (centre(iv) - t_mean),
            None => *own,
        })
        .collect()
}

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
