//! Timing samples that carry no timestamps (`Raw:` lines, a CSV without a time column, `x,y,z`
//! dumps) by the rate they arrive at, so the orientation filter integrates the gyroscope over
//! the board's real sample period whether it prints at 50, 100 or 200 Hz.
//!
//! Serial ports, USB and sockets deliver lines in bursts (a USB frame, an OS buffer), so the
//! time between two lines says little. The rate is counted instead: samples that arrived over
//! the last [`RATE_WINDOW_SECS`] divided by that time, re-estimated every
//! [`RATE_STEP_SECS`]; the rate used is the median of the last [`RATE_ESTIMATES`] estimates,
//! which a stall or a burst in one window does not move. Until the first estimate (after
//! [`RATE_MIN_SPAN_SECS`]) the samples are timed at the parser's default, 100 Hz.

use std::collections::VecDeque;

/// Window of one rate estimate, seconds.
pub const RATE_WINDOW_SECS: f64 = 2.0;
/// Shortest span of arrivals that gives an estimate, seconds.
pub const RATE_MIN_SPAN_SECS: f64 = 1.0;
/// Time between two estimates, seconds.
pub const RATE_STEP_SECS: f64 = 0.5;
/// Estimates the median is taken over (the last 4 s or so).
pub const RATE_ESTIMATES: usize = 9;

/// The arrival clock (see the module docs).
#[derive(Debug, Default)]
pub(super) struct ArrivalClock {
    /// `(now_secs, samples so far)` at each feed, the last [`RATE_WINDOW_SECS`].
    marks: VecDeque<(f64, u64)>,
    estimates: VecDeque<f64>,
    last_estimate_secs: Option<f64>,
    rate_hz: Option<f64>,
    /// The time the next sample gets, seconds.
    next_time_secs: f64,
}

impl ArrivalClock {
    /// `samples_total` samples had arrived by `now_secs` (the app's clock).
    pub(super) fn note(&mut self, now_secs: f64, samples_total: u64) {
        if !now_secs.is_finite() {
            return;
        }
        self.marks.push_back((now_secs, samples_total));
        while self
            .marks
            .front()
            .is_some_and(|(t, _)| now_secs - t > RATE_WINDOW_SECS)
        {
            self.marks.pop_front();
        }
        // Bounded even if the clock stands still.
        while self.marks.len() > 4096 {
            self.marks.pop_front();
        }
        if self
            .last_estimate_secs
            .is_some_and(|t| (0.0..RATE_STEP_SECS).contains(&(now_secs - t)))
        {
            return;
        }
        let (Some(&(t0, n0)), Some(&(t1, n1))) = (self.marks.front(), self.marks.back()) else {
            return;
        };
        let span = t1 - t0;
        // No samples in the window (a silent device): no estimate, the last rate stays.
        if span < RATE_MIN_SPAN_SECS || n1 <= n0 {
            return;
        }
        self.last_estimate_secs = Some(now_secs);
        self.estimates.push_back((n1 - n0) as f64 / span);
        while self.estimates.len() > RATE_ESTIMATES {
            self.estimates.pop_front();
        }
        let mut sorted: Vec<f64> = self.estimates.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        self.rate_hz = sorted.get(sorted.len() / 2).copied();
    }

    /// The rate the samples are timed at now, Hz (`None` before the first estimate).
    pub(super) fn rate_hz(&self) -> Option<f64> {
        self.rate_hz
    }

    /// The time of the next sample, seconds from the first: one period of the estimated rate
    /// (else `fallback_hz`) after the previous sample.
    pub(super) fn next_time_secs(&mut self, fallback_hz: f64) -> f64 {
        let t = self.next_time_secs;
        let rate = self
            .rate_hz
            .filter(|r| r.is_finite() && *r > 0.0)
            .unwrap_or(fallback_hz);
        self.next_time_secs += 1.0 / rate;
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples at `rate_hz` delivered in bursts of `burst` lines, fed at 60 frames a second.
    fn clock_for(rate_hz: f64, burst: u64, secs: f64) -> ArrivalClock {
        let mut clock = ArrivalClock::default();
        let mut arrived = 0_u64;
        let mut frame = 0_u32;
        loop {
            let now = f64::from(frame) / 60.0;
            if now > secs {
                break;
            }
            // Whole bursts only: what the device printed by now, rounded down to a burst.
            let printed = (now * rate_hz) as u64;
            arrived = arrived.max(printed / burst * burst);
            clock.note(now, arrived);
            frame += 1;
        }
        clock
    }

    #[test]
    fn the_rate_follows_a_50_or_200_hz_board_delivered_in_bursts() {
        for (rate, burst) in [(50.0, 1), (50.0, 7), (100.0, 3), (200.0, 16), (200.0, 1)] {
            let clock = clock_for(rate, burst, 6.0);
            let got = clock.rate_hz().expect("an estimate");
            assert!(
                (got / rate - 1.0).abs() < 0.03,
                "{rate} Hz in bursts of {burst}: {got}"
            );
        }
        // Before a second of arrivals: no estimate, the fallback times the samples.
        let mut clock = clock_for(50.0, 1, 0.5);
        assert_eq!(clock.rate_hz(), None);
        assert!(clock.next_time_secs(100.0).abs() < 1e-12);
        assert!((clock.next_time_secs(100.0) - 0.01).abs() < 1e-12);
    }
}
