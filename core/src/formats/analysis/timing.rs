//! The timing analysis: sample rate, jitter, gaps and time going backwards, from the sample
//! times in file order, exactly while they fit in memory ([`EXACT_TIMES`]) and in bounded memory
//! past that ([`BoundedSteps`]).

/// Sample times kept whole for the exact timing analysis (8 MB): up to this many samples the
/// median step, jitter, rate and gap list come from every step exactly, as over a recording in
/// memory; beyond it the steps go into a bounded histogram instead ([`BoundedSteps`]), so a
/// recording of any length is analysed in constant memory.
pub(super) const EXACT_TIMES: usize = 1 << 20;
/// Distinct bins of the step histogram at most; past it the bins are coarsened.
const MAX_STEP_BINS: usize = 1 << 16;
/// Gap candidates kept at most by the bounded analysis.
const MAX_GAP_CANDIDATES: usize = 1 << 16;
/// At most this many gaps are listed individually.
const MAX_LISTED_GAPS: usize = 20;
/// A step longer than this many median steps is a gap (at least one sample missing).
const GAP_FACTOR: f64 = 1.5;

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

impl Timing {
    /// The analysis before any step is seen: nothing known.
    pub(super) fn empty(source: TimeSource) -> Self {
        Self {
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
        }
    }
}

/// The timing analysis from every sample time, in file order: the exact analysis, used while
/// the times fit in [`EXACT_TIMES`].
pub(super) fn timing_exact(times: &[f64], mut t: Timing) -> Timing {
    // One pass over the times: every step, in order.
    let steps: Vec<f64> = times.array_windows().map(|[a, b]| b - a).collect();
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
    let Some(median) = crate::formats::units::median(&mut positive) else {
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
    t.dt_jitter_secs = crate::formats::units::median(&mut positive).map(|m| 1.482_6 * m);
    let mut largest: f64 = 0.0;
    // Step `i` follows sample `i`.
    for (i, (&dt, &time_secs)) in steps.iter().zip(times).enumerate() {
        if dt > hi {
            t.gaps += 1;
            t.gap_time_secs += dt - median;
            if t.first_gaps.len() < MAX_LISTED_GAPS {
                t.first_gaps.push(Gap {
                    after_sample: i,
                    time_secs,
                    dt_secs: dt,
                });
            }
        }
        largest = largest.max(dt);
    }
    t.largest_gap_secs = Some(largest);
    t
}

/// One bin of [`StepHistogram`]: the steps whose bits share a prefix.
#[derive(Clone, Copy, Debug)]
struct StepBin {
    count: u64,
    sum_secs: f64,
    min_secs: f64,
    max_secs: f64,
}

impl StepBin {
    /// The bin's step: exact when all its steps are equal (always, before any coarsening),
    /// else their mean.
    fn value_secs(&self) -> f64 {
        if self.min_secs.to_bits() == self.max_secs.to_bits() {
            self.min_secs
        } else {
            (self.sum_secs / self.count as f64).clamp(self.min_secs, self.max_secs)
        }
    }

    fn merge(&mut self, other: &Self) {
        self.count += other.count;
        self.sum_secs += other.sum_secs;
        self.min_secs = self.min_secs.min(other.min_secs);
        self.max_secs = self.max_secs.max(other.max_secs);
    }
}

/// A bounded histogram of the positive steps, keyed by the top bits of each step's `f64`
/// representation (monotonic in the value for positive numbers). It starts exact (one bin per
/// distinct step: a clock that ticks regularly has a few dozen); past [`MAX_STEP_BINS`] bins,
/// 4 more low bits are dropped from the keys, so a bin then spans a relative width of at most
/// 2^(shift − 52). A `BTreeMap`: sorted for the median, and O(log n) whatever the input.
#[derive(Debug, Default)]
struct StepHistogram {
    shift: u32,
    total: u64,
    bins: std::collections::BTreeMap<u64, StepBin>,
}

impl StepHistogram {
    #[inline]
    fn add(&mut self, dt_secs: f64) {
        self.total += 1;
        let key = dt_secs.to_bits() >> self.shift;
        let bin = self.bins.entry(key).or_insert(StepBin {
            count: 0,
            sum_secs: 0.0,
            min_secs: dt_secs,
            max_secs: dt_secs,
        });
        bin.merge(&StepBin {
            count: 1,
            sum_secs: dt_secs,
            min_secs: dt_secs,
            max_secs: dt_secs,
        });
        if self.bins.len() > MAX_STEP_BINS {
            self.coarsen();
        }
    }

    /// Merge bins until at most half the cap remain (the exponent bits alone, at shift 52,
    /// make at most 2048 bins, so this ends).
    fn coarsen(&mut self) {
        while self.bins.len() > MAX_STEP_BINS / 2 && self.shift < 60 {
            self.shift += 4;
            let old = std::mem::take(&mut self.bins);
            for (key, bin) in old {
                self.bins
                    .entry(key >> 4)
                    .and_modify(|b| b.merge(&bin))
                    .or_insert(bin);
            }
        }
    }
}

/// The timing analysis of a recording too long for [`EXACT_TIMES`], in bounded memory: the
/// steps are counted in a [`StepHistogram`], and the steps that could turn out to be among the
/// first gaps are kept as candidates.
///
/// The median step, the jitter (the median absolute deviation), the gap count and the gap list
/// are exact while the histogram has not been coarsened (fewer than [`MAX_STEP_BINS`] distinct
/// steps, the case of any regular clock); the rate and the gap time are the same sums as the
/// exact analysis, added in another order (they may differ in the last bits). After coarsening
/// the medians are within a relative 2^(shift − 52) of the exact ones.
#[derive(Debug, Default)]
pub(super) struct BoundedSteps {
    hist: StepHistogram,
    backwards_steps: u64,
    repeated_times: u64,
    largest_secs: f64,
    /// The bits of the [`MAX_LISTED_GAPS`] longest steps so far (a min-heap).
    longest: std::collections::BinaryHeap<std::cmp::Reverse<u64>>,
    /// Steps that fewer than [`MAX_LISTED_GAPS`] earlier steps equal or exceed, in file order:
    /// whatever the final gap threshold, the first gaps are among them.
    candidates: Vec<Gap>,
    /// Candidates no longer than this were dropped (see [`BoundedSteps::thin_candidates`]).
    candidate_floor_secs: f64,
}

impl BoundedSteps {
    /// Step `i` (after sample `i`, at `time_secs`), of `dt_secs`.
    #[inline]
    pub(super) fn step(&mut self, i: u64, time_secs: f64, dt_secs: f64) {
        if dt_secs > 0.0 {
            self.hist.add(dt_secs);
            let bits = dt_secs.to_bits();
            let record = self.longest.len() < MAX_LISTED_GAPS
                || self
                    .longest
                    .peek()
                    .is_some_and(|std::cmp::Reverse(shortest)| bits > *shortest);
            if record {
                self.longest.push(std::cmp::Reverse(bits));
                if self.longest.len() > MAX_LISTED_GAPS {
                    self.longest.pop();
                }
                if dt_secs > self.candidate_floor_secs {
                    self.candidates.push(Gap {
                        after_sample: usize::try_from(i).unwrap_or(usize::MAX),
                        time_secs,
                        dt_secs,
                    });
                    if self.candidates.len() > MAX_GAP_CANDIDATES {
                        self.thin_candidates();
                    }
                }
            }
        } else if dt_secs < 0.0 {
            self.backwards_steps += 1;
        } else {
            self.repeated_times += 1;
        }
        self.largest_secs = self.largest_secs.max(dt_secs);
    }

    /// Too many candidates (only when steps keep lengthening, each longer than the 20 longest
    /// before it): keep the longer half. The gap list may then miss gaps no longer than the
    /// dropped ones, the one way it can differ from the exact analysis.
    fn thin_candidates(&mut self) {
        let mut dts: Vec<f64> = self.candidates.iter().map(|g| g.dt_secs).collect();
        let Some(floor) = crate::formats::units::median(&mut dts) else {
            return;
        };
        self.candidates.retain(|g| g.dt_secs > floor);
        self.candidate_floor_secs = self.candidate_floor_secs.max(floor);
    }

    pub(super) fn timing(&self, mut t: Timing) -> Timing {
        t.backwards_steps = self.backwards_steps;
        t.repeated_times = self.repeated_times;
        // The step at rank total / 2 in sorted order: what `units::median` selects.
        let mid = self.hist.total / 2;
        let mut below = 0;
        let mut median = None;
        for bin in self.hist.bins.values() {
            below += bin.count;
            if below > mid {
                median = Some(bin.value_secs());
                break;
            }
        }
        let Some(median) = median else {
            return t;
        };
        t.median_dt_secs = Some(median);
        let (lo, hi) = (0.5 * median, GAP_FACTOR * median);
        let mut sum = 0.0;
        let mut n = 0u64;
        let mut deviations: Vec<(f64, u64)> = Vec::new();
        for bin in self.hist.bins.values() {
            let v = bin.value_secs();
            if (lo..=hi).contains(&v) {
                sum += bin.sum_secs;
                n += bin.count;
                deviations.push(((v - median).abs(), bin.count));
            } else if v > hi {
                t.gaps += bin.count;
                t.gap_time_secs += bin.sum_secs - bin.count as f64 * median;
            }
        }
        if n > 0 && sum > 0.0 {
            t.rate_hz = Some(n as f64 / sum);
        }
        deviations.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut below = 0;
        for (deviation, count) in deviations {
            below += count;
            if below > n / 2 {
                t.dt_jitter_secs = Some(1.482_6 * deviation);
                break;
            }
        }
        t.first_gaps = self
            .candidates
            .iter()
            .filter(|g| g.dt_secs > hi)
            .take(MAX_LISTED_GAPS)
            .copied()
            .collect();
        t.largest_gap_secs = Some(self.largest_secs);
        t
    }
}

/// 100 Hz with quantised jitter, gaps, backward steps and repeats.
#[cfg(test)]
pub(super) fn clock(n: usize) -> Vec<f64> {
    let mut t = 1000.0;
    (0..n)
        .map(|i| {
            t += match i % 9973 {
                5 => 0.5,
                6 => -0.2,
                7 => 0.0,
                _ => 0.01 + 1e-4 * ((i * 31 % 7) as f64 - 3.0),
            };
            t
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blank() -> Timing {
        Timing::empty(TimeSource::Timestamps)
    }

    fn bounded(times: &[f64]) -> Timing {
        let mut b = BoundedSteps::default();
        for (i, [a, c]) in times.array_windows().enumerate() {
            b.step(i as u64, *a, c - a);
        }
        b.timing(blank())
    }

    #[test]
    fn the_bounded_timing_is_the_exact_one_on_a_regular_clock() {
        let times = clock(300_000);
        let exact = timing_exact(&times, blank());
        let b = bounded(&times);
        assert_eq!(b.median_dt_secs, exact.median_dt_secs);
        assert_eq!(b.dt_jitter_secs, exact.dt_jitter_secs);
        assert_eq!(b.gaps, exact.gaps);
        assert!(exact.gaps > 20);
        assert_eq!(b.first_gaps, exact.first_gaps);
        assert_eq!(b.backwards_steps, exact.backwards_steps);
        assert_eq!(b.repeated_times, exact.repeated_times);
        assert_eq!(b.largest_gap_secs, exact.largest_gap_secs);
        // Sums in another order.
        let (r, e) = (b.rate_hz.unwrap_or(0.0), exact.rate_hz.unwrap_or(1.0));
        assert!((r - e).abs() < 1e-9 * e, "{r} {e}");
        assert!((b.gap_time_secs - exact.gap_time_secs).abs() < 1e-9);
    }

    #[test]
    fn the_histogram_stays_exact_up_to_its_cap() {
        let mut h = StepHistogram::default();
        for k in 0..(1_u32 << 16) {
            h.add(1e-3 + f64::from(k) * 1e-9);
        }
        assert_eq!((h.shift, h.bins.len()), (0, MAX_STEP_BINS));
        // One distinct step past the cap coarsens it to at most half.
        h.add(2e-3);
        assert!(
            h.shift > 0 && h.bins.len() <= MAX_STEP_BINS / 2,
            "{}",
            h.shift
        );
        assert_eq!(h.total, (1 << 16) + 1);
    }

    #[test]
    fn distinct_steps_coarsen_the_histogram_and_stay_close() {
        // Every step different (a free-running clock read with noise): the bins are merged.
        let mut t = 0.0;
        let times: Vec<f64> = (0..200_000_u32)
            .map(|i| {
                t += 0.01 * (1.0 + 0.3 * (f64::from(i) * 0.618_033_988_749_895).fract());
                t
            })
            .collect();
        let exact = timing_exact(&times, blank());
        let b = bounded(&times);
        let close = |a: Option<f64>, e: Option<f64>, tol: f64| {
            let (a, e) = (a.unwrap_or(f64::NAN), e.unwrap_or(f64::NAN));
            assert!((a - e).abs() <= tol * e.abs(), "{a} vs {e}");
        };
        // Within a bin's width (a relative 1e-5 here: 200,000 steps over 0.003 s in at most
        // 65,536 bins).
        close(b.median_dt_secs, exact.median_dt_secs, 1e-4);
        close(b.rate_hz, exact.rate_hz, 1e-9);
        close(b.dt_jitter_secs, exact.dt_jitter_secs, 1e-3);
        assert_eq!(b.gaps, exact.gaps);
    }

    #[test]
    fn steadily_lengthening_steps_still_list_the_first_gaps() {
        // Every step a new record: the candidates overflow and are thinned. 30,000 distinct
        // steps (each 10 times), so the histogram stays exact.
        let mut t = 0.0;
        let times: Vec<f64> = (0..300_000_u32)
            .map(|i| {
                // 0.01 s to 0.04 s: the median is 0.025 s, the last 25,000 steps are gaps.
                t += 0.01 * (1.0 + f64::from(i / 10) / 10_000.0);
                t
            })
            .collect();
        let exact = timing_exact(&times, blank());
        let b = bounded(&times);
        assert!(exact.gaps > 0);
        assert_eq!(b.first_gaps, exact.first_gaps);
        assert_eq!(b.gaps, exact.gaps);
    }
}
