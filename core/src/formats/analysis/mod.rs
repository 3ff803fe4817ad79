//! After parsing: sample rate from the timestamps (robust to jitter, gaps and outliers),
//! sample-and-hold detection, per-sensor statistics, and the JSON summary.

mod hold;
mod stats;
mod timing;

pub use hold::{HoldInfo, HoldReport};
pub use stats::{AxisStats, SensorStats};
pub use timing::{Gap, TimeSource, Timing};

use super::parser::Parsed;
use super::units::{MagUnit, UnitsReport};
use super::warnings::Kind;
use super::{FormatKind, ImuSample, Recording, Sensors};
use hold::HoldCounter;
use stats::{StatsCounter, stats};
use timing::{BoundedSteps, EXACT_TIMES, timing_exact};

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

/// The analysis of a recording built one sample at a time, in file order, so that a caller
/// may take the samples away as they are parsed (a file streamed at constant memory) and still
/// get the timing, sample-and-hold and statistics of all of them.
///
/// Memory is bounded: the sample times are kept only up to [`EXACT_TIMES`] (the exact
/// analysis, the same as over the whole recording), then [`BoundedSteps`] takes over.
#[derive(Debug, Default)]
pub(crate) struct Running {
    count: u64,
    first_time_secs: Option<f64>,
    last_time_secs: Option<f64>,
    /// Every sample time, until the bounded analysis takes over.
    times: Vec<f64>,
    bounded: Option<Box<BoundedSteps>>,
    hold: [HoldCounter; 3],
    stats: [StatsCounter; 3],
    /// The per-sensor statistics are not gathered ([`Running::skip_statistics`]).
    no_stats: bool,
    seen: Sensors,
}

/// What [`Running`] knows of all the samples, for the summary.
#[derive(Clone, Debug)]
pub(crate) struct Totals {
    samples: u64,
    duration_secs: Option<f64>,
    stats: [Option<AxisStats>; 3],
}

impl Running {
    /// The next sample in file order.
    #[inline]
    pub(crate) fn add(&mut self, s: &ImuSample) {
        let t = s.time_secs;
        if self.first_time_secs.is_none() {
            self.first_time_secs = Some(t);
        }
        if self.bounded.is_none() && self.times.len() >= EXACT_TIMES {
            self.go_bounded();
        }
        match (&mut self.bounded, self.last_time_secs) {
            (Some(bounded), Some(prev)) => bounded.step(self.count - 1, prev, t - prev),
            (Some(_), None) => {}
            (None, _) => self.times.push(t),
        }
        self.last_time_secs = Some(t);
        self.count += 1;
        let [g, a, m] = &mut self.hold;
        g.add(s.gyro_rad_per_s);
        a.add(s.accel_m_per_s2);
        m.add(s.mag_ut);
        if !self.no_stats {
            let [g, a, m] = &mut self.stats;
            g.add(s.gyro_rad_per_s);
            a.add(s.accel_m_per_s2);
            m.add(s.mag_ut);
        }
        self.seen.gyro |= s.gyro_rad_per_s.is_some();
        self.seen.accel |= s.accel_m_per_s2.is_some();
        self.seen.mag |= s.mag_ut.is_some();
    }

    /// Stop gathering the per-sensor statistics (minimum, maximum, mean: the summary's alone,
    /// about a third of the cost of a sample here); the totals then have none.
    pub(crate) fn skip_statistics(&mut self) {
        self.no_stats = true;
    }

    /// The steps so far into the bounded analysis; the times are dropped.
    fn go_bounded(&mut self) {
        let mut bounded = Box::<BoundedSteps>::default();
        let times = std::mem::take(&mut self.times);
        for (i, [a, b]) in times.array_windows().enumerate() {
            bounded.step(i as u64, *a, b - a);
        }
        self.bounded = Some(bounded);
    }

    /// The sensors seen in at least one sample so far.
    pub(crate) fn seen(&self) -> Sensors {
        self.seen
    }

    /// Samples added so far.
    pub(crate) fn count(&self) -> u64 {
        self.count
    }

    fn duration_secs(&self) -> Option<f64> {
        match (self.first_time_secs, self.last_time_secs) {
            (Some(a), Some(b)) if self.count > 1 => Some(b - a),
            _ => None,
        }
    }

    fn timing(&self, timestamps: bool, assumed_rate_hz: f64) -> Timing {
        let source = if timestamps {
            TimeSource::Timestamps
        } else {
            TimeSource::Synthesised
        };
        let mut t = Timing::empty(source);
        if !timestamps {
            t.rate_hz = Some(assumed_rate_hz);
            t.median_dt_secs = Some(1.0 / assumed_rate_hz);
            return t;
        }
        match &self.bounded {
            Some(bounded) => bounded.timing(t),
            None => timing_exact(&self.times, t),
        }
    }

    fn hold(&self) -> HoldReport {
        let duration = self.duration_secs();
        let [g, a, m] = &self.hold;
        HoldReport {
            gyro: g.finish(duration),
            accel: a.finish(duration),
            mag: m.finish(duration),
        }
    }

    fn totals(&self) -> Totals {
        let [g, a, m] = &self.stats;
        Totals {
            samples: self.count,
            duration_secs: self.duration_secs(),
            stats: if self.no_stats {
                [None; 3]
            } else {
                [g.finish(), a.finish(), m.finish()]
            },
        }
    }
}

/// Build the recording from the parser's output: the analysis covers the samples `running`
/// has seen (those taken while parsing) and then `parsed.samples`, which it adds; the totals
/// are for [`summary_streamed`].
pub(crate) fn assemble(parsed: Parsed, compressed: bool) -> (Recording, Totals) {
    let Parsed {
        format,
        samples,
        orientations,
        sensors,
        units,
        mut warnings,
        timestamps,
        assumed_rate_hz,
        mut running,
    } = parsed;
    for s in &samples {
        running.add(s);
    }
    let timing = running.timing(timestamps, assumed_rate_hz);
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
    let hold_report = running.hold();
    for (name, info) in [
        ("gyroscope", hold_report.gyro),
        ("accelerometer", hold_report.accel),
        ("magnetometer", hold_report.mag),
    ] {
        if let Some(h) = info
            && h.updates == 1
            && running.count() >= 20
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
    let recording = Recording {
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
    };
    (recording, running.totals())
}

/// The summary from the recording's metadata and the per-sample figures.
fn summary_of(
    rec: &Recording,
    samples: usize,
    duration_secs: Option<f64>,
    [gyro, accel, mag]: [Option<AxisStats>; 3],
) -> Summary {
    let mag_unscaled = rec
        .units
        .mag
        .as_ref()
        .is_some_and(|n| n.source_unit == MagUnit::Unscaled.label());
    Summary {
        format: rec.format,
        compressed: rec.compressed,
        samples,
        duration_secs,
        rate_hz: rec.rate_hz(),
        timing: rec.timing.clone(),
        sensors: rec.sensors,
        units: rec.units.clone(),
        stats: SensorStats {
            gyro_rad_per_s: gyro,
            accel_m_per_s2: accel,
            mag_ut: if mag_unscaled { None } else { mag },
            mag_counts: if mag_unscaled { mag } else { None },
        },
        sample_and_hold: rec.sample_and_hold.clone(),
        warnings: rec.warnings.clone(),
        warnings_total: rec.warnings_total,
    }
}

/// Build the summary of a (whole) recording.
pub(crate) fn summary(rec: &Recording) -> Summary {
    summary_of(
        rec,
        rec.samples.len(),
        rec.duration_secs(),
        [
            stats(&rec.samples, |s| s.gyro_rad_per_s),
            stats(&rec.samples, |s| s.accel_m_per_s2),
            stats(&rec.samples, |s| s.mag_ut),
        ],
    )
}

/// The summary of a recording whose samples were (partly) taken while it was parsed: the
/// counts and statistics are the running ones, over every sample.
pub(crate) fn summary_streamed(rec: &Recording, totals: &Totals) -> Summary {
    summary_of(
        rec,
        usize::try_from(totals.samples).unwrap_or(usize::MAX),
        totals.duration_secs,
        totals.stats,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use timing::clock;

    #[test]
    fn a_running_analysis_past_the_exact_buffer_matches_the_bounded_one() {
        let times = clock(EXACT_TIMES + 5000);
        let mut running = Running::default();
        for &t in &times {
            running.add(&ImuSample {
                time_secs: t,
                gyro_rad_per_s: None,
                accel_m_per_s2: None,
                mag_ut: Some(Vector3::new(t, 1.0, 2.0)),
            });
        }
        assert!(running.times.is_empty() && running.bounded.is_some());
        let t = running.timing(true, 100.0);
        let exact = timing_exact(&times, Timing::empty(TimeSource::Timestamps));
        assert_eq!(t.median_dt_secs, exact.median_dt_secs);
        assert_eq!(t.first_gaps, exact.first_gaps);
        assert_eq!(t.gaps, exact.gaps);
        assert_eq!(running.totals().samples, times.len() as u64);
    }
}
