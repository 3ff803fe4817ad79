//! After parsing: sample rate from the timestamps (robust to jitter, gaps and outliers),
//! sample-and-hold detection, per-sensor statistics, and the JSON summary.

use nalgebra::Vector3;

use super::parser::Parsed;
use super::units::{MagUnit, UnitsReport};
use super::warnings::Kind;
use super::{FormatKind, ImuSample, Recording, Sensors};

/// At most this many gaps are listed individually.
const MAX_LISTED_GAPS: usize = 20;
/// A step longer than this many median steps is a gap (at least one sample missing).
const GAP_FACTOR: f64 = 1.5;
/// A sensor whose reading repeats exactly in at least this fraction of samples is
/// sample-and-hold (it updates slower than the stream).
const HOLD_FRACTION: f64 = 0.5;

/// Where the sample times come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeSource {
    /// A time column in the file.
    Timestamps,
    /// No timestamps: times are `index / assumed rate`.
    Synthesised,
}

/// One gap in the timestamps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Gap {
    /// Index of the sample after which the gap starts.
    pub after_sample: usize,
    /// Time at the start of the gap, s.
    pub time_secs: f64,
    /// Length of the step, s.
    pub dt_secs: f64,
}

/// The timing analysis of a recording.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Timing {
    /// Where the times come from.
    pub source: TimeSource,
    /// Estimated sample rate, Hz: the inverse of the mean of the steps within
    /// `[0.5, 1.5]` × the median step (robust to gaps, outliers and quantised timestamps).
    pub rate_hz: Option<f64>,
    /// Median step between consecutive samples, s.
    pub median_dt_secs: Option<f64>,
    /// Robust spread of the regular steps (1.4826 × median absolute deviation), s.
    pub dt_jitter_secs: Option<f64>,
    /// Number of steps longer than 1.5 median steps.
    pub gaps: u64,
    /// Longest step, s.
    pub largest_gap_secs: Option<f64>,
    /// Time spent in gaps beyond the regular step, s.
    pub gap_time_secs: f64,
    /// The first gaps (at most 20).
    pub first_gaps: Vec<Gap>,
    /// Steps where time went backwards.
    pub backwards_steps: u64,
    /// Steps where time repeated exactly.
    pub repeated_times: u64,
}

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

/// The summary `imulab info` prints as JSON.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Detected format.
    pub format: FormatKind,
    /// Whether the input was gzip-compressed.
    pub compressed: bool,
    /// Number of samples.
    pub samples: usize,
    /// Last minus first sample time, s.
    pub duration_secs: Option<f64>,
    /// Estimated (or, without timestamps, assumed) sample rate, Hz.
    pub rate_hz: Option<f64>,
    /// Details of the timing analysis.
    pub timing: Timing,
    /// Which sensors are present.
    pub sensors: Sensors,
    /// Source units per sensor and how each was determined.
    pub units: UnitsReport,
    /// Per-sensor min/max/mean.
    pub stats: SensorStats,
    /// Sample-and-hold detection per sensor.
    pub sample_and_hold: HoldReport,
    /// Warnings (the first of each kind, then a count).
    pub warnings: Vec<String>,
    /// Total number of warnings, including those not listed.
    pub warnings_total: u64,
}

fn timing(samples: &[ImuSample], timestamps: bool, assumed_rate_hz: f64) -> Timing {
    let source = if timestamps {
        TimeSource::Timestamps
    } else {
        TimeSource::Synthesised
    };
    let mut t = Timing {
        source,
        rate_hz: None,
        median_dt_secs: None,
        dt_jitter_secs: None,
        gaps: 0,
        largest_gap_secs: None,
        gap_time_secs: 0.0,
        first_gaps: Vec::new(),
        backwards_steps: 0,
        repeated_times: 0,
    };
    if !timestamps {
        t.rate_hz = Some(assumed_rate_hz);
        t.median_dt_secs = Some(1.0 / assumed_rate_hz);
        return t;
    }
    // One pass over the samples (they are large; the steps are small): every step, in order.
    let steps: Vec<f64> = samples
        .array_windows()
        .map(|[a, b]| b.time_secs - a.time_secs)
        .collect();
    let mut positive: Vec<f64> = Vec::with_capacity(steps.len());
    for &dt in &steps {
        if dt > 0.0 {
            positive.push(dt);
        } else if dt < 0.0 {
            t.backwards_steps += 1;
        } else {
            t.repeated_times += 1;
        }
    }
    let Some(median) = super::units::median(&mut positive) else {
        return t;
    };
    t.median_dt_secs = Some(median);
    let (lo, hi) = (0.5 * median, GAP_FACTOR * median);
    let mut sum = 0.0;
    let mut n = 0u64;
    // `positive` is reordered by the median selection; reuse it for the deviations.
    positive.retain(|d| (lo..=hi).contains(d));
    for d in &mut positive {
        sum += *d;
        n += 1;
        *d = (*d - median).abs();
    }
    if n > 0 && sum > 0.0 {
        t.rate_hz = Some(n as f64 / sum);
    }
    t.dt_jitter_secs = super::units::median(&mut positive).map(|m| 1.482_6 * m);
    let mut largest: f64 = 0.0;
    // Step `i` follows sample `i`.
    for (i, (&dt, sample)) in steps.iter().zip(samples).enumerate() {
        if dt > hi {
            t.gaps += 1;
            t.gap_time_secs += dt - median;
            if t.first_gaps.len() < MAX_LISTED_GAPS {
                t.first_gaps.push(Gap {
                    after_sample: i,
                    time_secs: sample.time_secs,
                    dt_secs: dt,
                });
            }
        }
        largest = largest.max(dt);
    }
    t.largest_gap_secs = Some(largest);
    t
}

/// Running sample-and-hold counters of one sensor.
#[derive(Default)]
struct HoldCounter {
    prev: Option<Vector3<f64>>,
    present: u64,
    repeats: u64,
    updates: u64,
}

impl HoldCounter {
    #[inline]
    fn add(&mut self, v: Option<Vector3<f64>>) {
        let Some(v) = v else { return };
        self.present += 1;
        if self.prev == Some(v) {
            self.repeats += 1;
        } else {
            self.updates += 1;
        }
        self.prev = Some(v);
    }

    fn finish(self, duration: Option<f64>) -> Option<HoldInfo> {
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

/// Sample-and-hold analysis of all three sensors in one pass.
fn hold(samples: &[ImuSample], duration: Option<f64>) -> HoldReport {
    let (mut g, mut a, mut m) = (
        HoldCounter::default(),
        HoldCounter::default(),
        HoldCounter::default(),
    );
    for s in samples {
        g.add(s.gyro_rad_per_s);
        a.add(s.accel_m_per_s2);
        m.add(s.mag_ut);
    }
    HoldReport {
        gyro: g.finish(duration),
        accel: a.finish(duration),
        mag: m.finish(duration),
    }
}

fn stats(
    samples: &[ImuSample],
    get: impl Fn(&ImuSample) -> Option<Vector3<f64>>,
) -> Option<AxisStats> {
    let mut count = 0u64;
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    let mut sum = [0.0f64; 3];
    let mut norm_sum = 0.0;
    for s in samples {
        let Some(v) = get(s) else { continue };
        count += 1;
        for (((lo, hi), total), x) in min.iter_mut().zip(&mut max).zip(&mut sum).zip(v.iter()) {
            *lo = lo.min(*x);
            *hi = hi.max(*x);
            *total += x;
        }
        norm_sum += v.norm();
    }
    (count > 0).then(|| AxisStats {
        count,
        min,
        max,
        mean: sum.map(|x| x / count as f64),
        mean_norm: norm_sum / count as f64,
    })
}

/// Build the recording from the parser's output.
pub(crate) fn assemble(parsed: Parsed, compressed: bool) -> Recording {
    let Parsed {
        format,
        samples,
        orientations,
        sensors,
        units,
        mut warnings,
        timestamps,
        assumed_rate_hz,
    } = parsed;
    let timing = timing(&samples, timestamps, assumed_rate_hz);
    let duration = match (samples.first(), samples.last()) {
        (Some(a), Some(b)) if samples.len() > 1 => Some(b.time_secs - a.time_secs),
        _ => None,
    };
    if timing.gaps > 0 {
        let (n, total, largest) = (
            timing.gaps,
            timing.gap_time_secs,
            timing.largest_gap_secs.unwrap_or(0.0),
        );
        warnings.push(
            Kind::Timing,
            format!("{n} gap(s) in the timestamps ({total:.3} s missing in all; the longest step is {largest:.3} s)"),
        );
    }
    if timing.backwards_steps > 0 || timing.repeated_times > 0 {
        let (b, r) = (timing.backwards_steps, timing.repeated_times);
        warnings.push(Kind::Timing, format!("time is not strictly increasing: {b} backward step(s), {r} repeated time(s); samples kept in file order"));
    }
    let hold_report = hold(&samples, duration);
    for (name, info) in [
        ("gyroscope", hold_report.gyro),
        ("accelerometer", hold_report.accel),
        ("magnetometer", hold_report.mag),
    ] {
        if let Some(h) = info
            && h.updates == 1
            && samples.len() >= 20
        {
            warnings.push(
                Kind::Timing,
                format!("{name} reading never changes (the same value in all samples)"),
            );
        }
        if let Some(h) = info
            && h.sample_and_hold
        {
            let rate = h
                .effective_rate_hz
                .map_or_else(|| "unknown".to_owned(), |r| format!("{r:.2} Hz"));
            let pct = h.repeated_fraction * 100.0;
            warnings.push(Kind::Timing, format!("{name} is sample-and-hold: {pct:.1} % of its readings repeat the previous one; it updates at about {rate}"));
        }
    }
    let warnings_total = warnings.total();
    let _ = warnings.count(Kind::Units);
    Recording {
        format,
        samples,
        orientations,
        sensors,
        units,
        timing,
        sample_and_hold: hold_report,
        warnings: warnings.into_messages(),
        warnings_total,
        compressed,
    }
}

/// Build the summary of a recording.
pub(crate) fn summary(rec: &Recording) -> Summary {
    let mag_unscaled = rec
        .units
        .mag
        .as_ref()
        .is_some_and(|n| n.source_unit == MagUnit::Unscaled.label());
    let mag = stats(&rec.samples, |s| s.mag_ut);
    Summary {
        format: rec.format,
        compressed: rec.compressed,
        samples: rec.samples.len(),
        duration_secs: rec.duration_secs(),
        rate_hz: rec.rate_hz(),
        timing: rec.timing.clone(),
        sensors: rec.sensors,
        units: rec.units.clone(),
        stats: SensorStats {
            gyro_rad_per_s: stats(&rec.samples, |s| s.gyro_rad_per_s),
            accel_m_per_s2: stats(&rec.samples, |s| s.accel_m_per_s2),
            mag_ut: if mag_unscaled { None } else { mag },
            mag_counts: if mag_unscaled { mag } else { None },
        },
        sample_and_hold: rec.sample_and_hold.clone(),
        warnings: rec.warnings.clone(),
        warnings_total: rec.warnings_total,
    }
}
