//! The filter plots' points: the full-resolution trace of the latest samples and the whole
//! run decimated, joined for a window of any length.

use std::collections::VecDeque;

use super::super::overview::DecimatedTrace;
use super::LivePipeline;
use crate::orientation::TracePoint;

impl LivePipeline {
    /// The plot points of the latest samples (at most
    /// [`PipelineOptions::trace_points`](super::PipelineOptions::trace_points)),
    /// oldest first.
    pub fn trace(&self) -> &VecDeque<TracePoint> {
        &self.trace
    }

    /// The whole run's plot points, decimated (see [`DecimatedTrace`]).
    pub fn overview(&self) -> &DecimatedTrace {
        &self.overview
    }

    /// The plot points of the last `window_secs` of the stream, oldest first, their times
    /// relative to the latest point (so `-window_secs..=0`): the full-resolution trace, and
    /// before its start (a long window at a high rate) the decimated overview of the run.
    pub fn plot_trace(&self, window_secs: f64) -> Vec<TracePoint> {
        let Some(latest) = self.trace.back().map(|t| t.time_secs) else {
            return Vec::new();
        };
        let relative = |t: &TracePoint| TracePoint {
            time_secs: t.time_secs - latest,
            ..*t
        };
        let in_window = |t: &&TracePoint| latest - t.time_secs <= window_secs;
        let start = self.trace.front().map_or(latest, |t| t.time_secs);
        // Newest first until the window is full, then back in time order.
        let mut points: Vec<TracePoint> = self
            .trace
            .iter()
            .rev()
            .take_while(in_window)
            .map(relative)
            .collect();
        if points.len() == self.trace.len() {
            points.extend(
                self.overview
                    .points()
                    .iter()
                    .rev()
                    .skip_while(|t| t.time_secs >= start)
                    .take_while(in_window)
                    .map(relative),
            );
        }
        points.reverse();
        points
    }
}
