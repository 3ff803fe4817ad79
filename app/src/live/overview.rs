//! A decimated plot history: the whole of a live run at coarser resolution in bounded memory.
//!
//! The pipeline keeps the latest [`super::TRACE_MAX_POINTS`] plot points at full resolution
//! (60 s at 1 kHz); the filter plots' window goes to 600 s. This keeps every `stride`-th point
//! of the whole run beside it: when [`OVERVIEW_MAX_POINTS`] are held, every other one is dropped
//! and the stride doubles, so an hour at 1 kHz is a point every 0.5–1 s. The plots thin what
//! they draw to a few hundred points per line anyway, by the same kind of stride.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use crate::orientation::TracePoint;

/// Most points the overview holds (it halves itself when full).
pub const OVERVIEW_MAX_POINTS: usize = 8192;

/// See the module docs.
#[derive(Clone, Debug)]
pub struct DecimatedTrace {
    points: Vec<TracePoint>,
    /// Points of the run per point kept (a power of two).
    stride: u64,
    /// Points pushed since the start.
    seen: u64,
}

impl Default for DecimatedTrace {
    fn default() -> Self {
        Self {
            points: Vec::new(),
            stride: 1,
            seen: 0,
        }
    }
}

impl DecimatedTrace {
    /// Add the run's next point (kept when its index is a multiple of the stride).
    pub fn push(&mut self, point: TracePoint) {
        if self.seen.is_multiple_of(self.stride) {
            if self.points.len() >= OVERVIEW_MAX_POINTS {
                // Keep the points whose index is a multiple of the doubled stride: the even
                // positions, as every point kept has an index that is a multiple of the stride.
                let mut k = 0;
                self.points.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.stride = self.stride.saturating_mul(2);
            }
            if self.seen.is_multiple_of(self.stride) {
                self.points.push(point);
            }
        }
        self.seen += 1;
    }

    /// The points kept, oldest first.
    pub fn points(&self) -> &[TracePoint] {
        &self.points
    }

    /// Points kept.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether nothing is kept.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Points of the run per point kept.
    pub fn stride(&self) -> u64 {
        self.stride
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64) -> TracePoint {
        TracePoint {
            time_secs: t,
            ..TracePoint::default()
        }
    }

    #[test]
    fn keeps_the_whole_run_evenly_within_its_bound() {
        let mut d = DecimatedTrace::default();
        let n = 100_000_u32;
        for i in 0..n {
            d.push(at(f64::from(i)));
            assert!(d.len() <= OVERVIEW_MAX_POINTS);
        }
        // 100,000 / 8192 → stride 16: 6250 points, every 16th from the first.
        assert_eq!(d.stride(), 16);
        assert_eq!(d.len(), 6250);
        for (k, p) in d.points().iter().enumerate() {
            assert!((p.time_secs - 16.0 * k as f64).abs() < 1e-12, "{k}");
        }
        assert_eq!(d.points().first().map(|p| p.time_secs), Some(0.0));
        assert!(
            d.points()
                .last()
                .is_some_and(|p| p.time_secs >= f64::from(n) - 16.0)
        );
    }
}
