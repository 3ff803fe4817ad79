//! Long runs: what a live session holds in memory, and the checks a soak run makes
//! on it. `examples/soak.rs` (an hour of the simulated device at 1 kHz, headless and sped up)
//! and `tests/live_soak.rs` (a few simulated minutes) drive a [`LiveSession`] with a simulated
//! clock and read [`LiveSession::buffer_sizes`] every simulated minute.
//!
//! Every buffer that could grow with the length of a stream is listed in [`BufferSizes`] with
//! its bound; [`BufferSizes::check`] says which one is over it.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use super::{
    CONSOLE_LINE_MAX_CHARS, HISTORY_MAX_SAMPLES, LiveSession, MAX_RECORDED_SAMPLES,
    OVERVIEW_MAX_POINTS, PipelineOptions,
};

/// Lengths (and, for the largest, capacities) of every buffer of a live session that grows with
/// the stream, each with its bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferSizes {
    /// Samples parsed since connecting (not a buffer: the run's length).
    pub samples_total: u64,
    /// Samples in the pipeline's history, its capacity, and the cap now (follows the measured
    /// rate, at most [`HISTORY_MAX_SAMPLES`]).
    pub history: (usize, usize, usize),
    /// Full-resolution plot points ([`PipelineOptions::trace_points`], at most
    /// [`super::TRACE_MAX_POINTS`] by default) and capacity.
    pub trace: (usize, usize),
    /// Decimated plot points of the whole run ([`OVERVIEW_MAX_POINTS`]) and the run's samples
    /// per point.
    pub overview: (usize, u64),
    /// Console lines (the pipeline's option, 500 by default) and the longest, characters.
    pub console: (usize, usize),
    /// Readings in the live calibration buffer (its capacity, 650 by default).
    pub calibration_points: usize,
    /// Points of the live point cloud the view draws (as many as the calibration buffer).
    pub cloud_points: usize,
    /// Samples (or device orientations) in the running recording ([`MAX_RECORDED_SAMPLES`]).
    pub recorder: Option<usize>,
}

impl LiveSession {
    /// What the session holds now (see [`BufferSizes`]).
    pub fn buffer_sizes(&self) -> BufferSizes {
        let p = self.pipeline();
        BufferSizes {
            samples_total: p.samples_total(),
            history: (p.history().len(), p.history().capacity(), p.history_cap()),
            trace: (p.trace().len(), p.trace().capacity()),
            overview: (p.overview().len(), p.overview().stride()),
            console: (
                p.console().len(),
                p.console()
                    .iter()
                    .map(|l| l.text.chars().count())
                    .max()
                    .unwrap_or(0),
            ),
            calibration_points: p.buffer().points().len(),
            cloud_points: self.cloud.points_ut.len(),
            recorder: self.recorder().map(super::Recorder::len),
        }
    }
}

impl BufferSizes {
    /// Which buffers are over their bounds (empty: all within), given the pipeline's options.
    pub fn check(&self, options: &PipelineOptions) -> Vec<String> {
        let console_lines = options.console_lines;
        let calibration_capacity = options.buffer.capacity;
        let trace_points = options.trace_points.max(1);
        let mut over = Vec::new();
        let (len, capacity, cap) = self.history;
        if len > cap || cap > HISTORY_MAX_SAMPLES {
            over.push(format!(
                "history {len} over its cap {cap} (max {HISTORY_MAX_SAMPLES})"
            ));
        }
        // The ring grows by doubling up to the cap plus 1/32 (a measured rate that wobbles).
        if capacity > cap + cap / 16 + 1024 {
            over.push(format!("history capacity {capacity} for a cap of {cap}"));
        }
        if self.trace.0 > trace_points {
            over.push(format!("trace {} > {trace_points}", self.trace.0));
        }
        if self.overview.0 > OVERVIEW_MAX_POINTS {
            over.push(format!(
                "overview {} > {OVERVIEW_MAX_POINTS}",
                self.overview.0
            ));
        }
        if self.console.0 > console_lines.max(1) || self.console.1 > CONSOLE_LINE_MAX_CHARS + 1 {
            over.push(format!(
                "console {} lines (max {console_lines}), longest {} characters",
                self.console.0, self.console.1
            ));
        }
        if self.calibration_points > calibration_capacity {
            over.push(format!(
                "calibration buffer {} > {calibration_capacity}",
                self.calibration_points
            ));
        }
        if self.cloud_points > calibration_capacity {
            over.push(format!(
                "live cloud {} > {calibration_capacity}",
                self.cloud_points
            ));
        }
        if let Some(n) = self.recorder
            && n > MAX_RECORDED_SAMPLES
        {
            over.push(format!("recorder {n} > {MAX_RECORDED_SAMPLES}"));
        }
        over
    }
}

/// Whether `q` is finite and unit to `1e-9`.
pub fn quaternion_ok(q: &nalgebra::UnitQuaternion<f64>) -> bool {
    q.coords.iter().all(|c| c.is_finite()) && (q.quaternion().norm() - 1.0).abs() < 1e-9
}

/// A soak run's settings (see `imulab soak --help`, hidden, and `examples/soak.rs`).
#[derive(Clone, Debug, PartialEq)]
pub struct SoakOptions {
    /// Simulated minutes. Default 60.
    pub minutes: f64,
    /// The simulated device's rate, Hz (10–1000). Default 1000.
    pub rate_hz: f64,
    /// Simulated time per frame, seconds (at most 0.5). Default 1/60.
    pub frame_secs: f64,
    /// Record from the start (the recorder stops at its cap and says so). Default off.
    pub record: bool,
    /// The filters run, primary first. Default the app's default filter.
    pub filters: Vec<String>,
    /// The filter plots' window read every frame, seconds (at most 600). Default 10, the
    /// app's default.
    pub window_secs: f64,
}

impl Default for SoakOptions {
    fn default() -> Self {
        Self {
            minutes: 60.0,
            rate_hz: 1000.0,
            frame_secs: 1.0 / 60.0,
            record: false,
            filters: vec![crate::orientation::APP_DEFAULT_FILTER.to_owned()],
            window_secs: 10.0,
        }
    }
}

impl SoakOptions {
    /// The simulated device's configuration.
    pub fn device(&self) -> super::SimDeviceConfig {
        super::SimDeviceConfig {
            rate_hz: self.rate_hz,
            ..super::SimDeviceConfig::default()
        }
        .clamped()
    }

    /// The filters as the app's choice.
    pub fn choice(&self) -> crate::orientation::FilterChoice {
        crate::orientation::FilterChoice {
            slots: self
                .filters
                .iter()
                .map(|n| crate::orientation::FilterSlot::named(n))
                .collect(),
        }
    }
}

/// `VmRSS` and `VmHWM` of this process, MB (`None` where `/proc/self/status` is not there).
#[cfg(not(target_arch = "wasm32"))]
pub fn memory_mb() -> (Option<f64>, Option<f64>) {
    let Ok(status) = std::fs::read_to_string("/proc/self/status") else {
        return (None, None);
    };
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|rest| {
                rest.trim()
                    .trim_end_matches("kB")
                    .trim()
                    .parse::<f64>()
                    .ok()
            })
            .map(|kib| kib / 1024.0)
    };
    (field("VmRSS:"), field("VmHWM:"))
}

/// What a soak run checks, minute by minute, and its verdict.
#[cfg(not(target_arch = "wasm32"))]
#[derive(Debug, Default)]
pub struct Verdict {
    /// The checks that failed.
    pub failures: Vec<String>,
    /// Worst orientation error against the simulator's truth after minute 2, degrees.
    pub worst_late_error_deg: f64,
    /// Worst live hard-iron error against the truth after minute 2, µT.
    pub worst_hard_iron_error_ut: f64,
    /// `(minute, VmRSS MB)`.
    pub rss_mb: Vec<(f64, f64)>,
}

#[cfg(not(target_arch = "wasm32"))]
impl Verdict {
    /// The table's header line.
    pub fn header() -> String {
        format!(
            "{:>5} {:>7} {:>7} {:>7} {:>9} {:>24} {:>12} {:>10} {:>4} {:>4} {:>4} {:>8} {:>6} \
             {:>7} {:>5}",
            "min",
            "wall s",
            "RSS MB",
            "HWM MB",
            "samples",
            "history len/cap/capacity",
            "trace/capac.",
            "overview×s",
            "cons",
            "cal",
            "cld",
            "recorder",
            "err °",
            "hard µT",
            "fit %"
        )
    }

    /// Check `session` after `minute` simulated minutes and `wall_secs` of wall time; returns
    /// the table line.
    pub fn minute(&mut self, minute: f64, wall_secs: f64, session: &LiveSession) -> String {
        let sizes = session.buffer_sizes();
        for over in sizes.check(session.pipeline().options()) {
            self.failures.push(format!("minute {minute:.0}: {over}"));
        }
        let q = session.earth_from_body();
        if !quaternion_ok(&q) {
            self.failures
                .push(format!("minute {minute:.0}: quaternion {:?}", q.coords));
        }
        let sim = session.source().as_sim();
        let error_deg = session.pipeline().latest().and_then(|latest| {
            sim?.truth_at(latest.sample.time_secs)
                .map(|truth| latest.earth_from_body.angle_to(&truth).to_degrees())
        });
        let cal = session.pipeline().live_calibration();
        let hard_iron_error = cal
            .zip(sim)
            .map(|(c, s)| (c.hard_iron - s.hard_iron_ut()).norm());
        let fit_error = cal.map(|c| c.fit_error_percent);
        if minute >= 2.0 {
            match (error_deg, hard_iron_error) {
                (Some(e), Some(h)) => {
                    self.worst_late_error_deg = self.worst_late_error_deg.max(e);
                    self.worst_hard_iron_error_ut = self.worst_hard_iron_error_ut.max(h);
                }
                _ => self.failures.push(format!(
                    "minute {minute:.0}: no orientation truth or no live calibration"
                )),
            }
        }
        let (rss, hwm) = memory_mb();
        if let Some(rss) = rss {
            self.rss_mb.push((minute, rss));
        }
        let opt = |v: Option<f64>, digits: usize| {
            v.map_or_else(|| "–".to_owned(), |v| format!("{v:.digits$}"))
        };
        let (h_len, h_capacity, h_cap) = sizes.history;
        format!(
            "{minute:>5.0} {wall_secs:>7.1} {:>7} {:>7} {:>9} {:>24} {:>12} {:>10} {:>4} {:>4} \
             {:>4} {:>8} {:>6} {:>7} {:>5}",
            opt(rss, 1),
            opt(hwm, 1),
            sizes.samples_total,
            format!("{h_len}/{h_cap}/{h_capacity}"),
            format!("{}/{}", sizes.trace.0, sizes.trace.1),
            format!("{}×{}", sizes.overview.0, sizes.overview.1),
            sizes.console.0,
            sizes.calibration_points,
            sizes.cloud_points,
            sizes
                .recorder
                .map_or_else(|| "–".to_owned(), |n| n.to_string()),
            opt(error_deg, 2),
            opt(hard_iron_error, 2),
            opt(fit_error, 2),
        )
    }

    /// The end of the run: orientation, calibration and memory checks; the summary lines and
    /// whether every check passed. `settled_minute`: when every buffer is full (RSS may not grow
    /// by more than 8 MB after it).
    pub fn finish(&mut self, settled_minute: f64) -> (Vec<String>, bool) {
        let mut lines = vec![format!(
            "orientation error vs truth after minute 2: worst {:.2}°; live hard iron: worst \
             {:.2} µT off the truth",
            self.worst_late_error_deg, self.worst_hard_iron_error_ut
        )];
        if self.worst_late_error_deg > 10.0 {
            self.failures.push(format!(
                "orientation error up to {:.2}°",
                self.worst_late_error_deg
            ));
        }
        if self.worst_hard_iron_error_ut > 3.0 {
            self.failures.push(format!(
                "hard iron up to {:.2} µT off",
                self.worst_hard_iron_error_ut
            ));
        }
        let settled = self
            .rss_mb
            .iter()
            .find(|(m, _)| *m >= settled_minute)
            .copied();
        if let (Some((m0, r0)), Some((m1, r1))) = (settled, self.rss_mb.last().copied())
            && m1 > m0
        {
            lines.push(format!(
                "memory: RSS {r0:.1} MB at minute {m0:.0}, {r1:.1} MB at minute {m1:.0} ({:+.1} MB)",
                r1 - r0
            ));
            if r1 - r0 > 8.0 {
                self.failures
                    .push(format!("RSS grew {:.1} MB after minute {m0:.0}", r1 - r0));
            }
        }
        if self.failures.is_empty() {
            lines.push("soak: ok".to_owned());
        } else {
            lines.extend(self.failures.iter().map(|f| format!("FAIL: {f}")));
        }
        (lines, self.failures.is_empty())
    }
}

/// The minute after which every buffer of a run is full: the history (10 minutes) or, when
/// recording, the recorder (≈ 17 minutes at 1 kHz), plus two.
pub fn settled_minute(options: &SoakOptions) -> f64 {
    if options.record {
        (super::MAX_RECORDED_SAMPLES as f64 / options.device().rate_hz / 60.0).ceil() + 2.0
    } else {
        12.0
    }
}

/// Run a soak on a [`LiveSession`] (the simulated device, a frame every
/// [`SoakOptions::frame_secs`] of simulated time, and what the panels read every frame: the
/// filter plots' window, ghosts, readouts, the bridge status), printing a line per simulated
/// minute to `out`. Returns whether every check passed.
#[cfg(not(target_arch = "wasm32"))]
pub fn run_session(options: &SoakOptions, out: &mut dyn std::io::Write) -> bool {
    use super::{LiveAction, PipelineOptions, SimDevice};
    let device = options.device();
    let frame_secs = options.frame_secs.clamp(1e-4, 0.5);
    let window_secs = options.window_secs.clamp(1.0, 600.0);
    // Printing to a closed pipe: carry on, the verdict is the exit status.
    let mut say = |line: &str| {
        let _ = writeln!(out, "{line}");
    };
    say(&format!(
        "soak: {:.0} simulated minutes of the simulated device at {:.0} Hz (MotionCal Raw:) \
         through a LiveSession, frames of {:.2} ms, filters {}, plot window {window_secs:.0} s, \
         recording {}",
        options.minutes,
        device.rate_hz,
        frame_secs * 1000.0,
        options.filters.join(","),
        if options.record { "on" } else { "off" },
    ));
    let (rss0, _) = memory_mb();
    say(&format!(
        "RSS before connecting: {} MB",
        rss0.map_or("–".to_owned(), |v| format!("{v:.1}"))
    ));
    say(&Verdict::header());
    let mut verdict = Verdict::default();
    let mut session = LiveSession::with_options(
        Box::new(SimDevice::new(&device)),
        &PipelineOptions::default(),
    );
    session.set_filters(&options.choice());
    if options.record {
        session.handle(&LiveAction::StartRecording);
    }
    let start = std::time::Instant::now();
    let total_secs = options.minutes.max(0.0) * 60.0;
    let frames = (total_secs / frame_secs).round() as u64;
    let frames_per_minute = (60.0 / frame_secs).round().max(1.0) as u64;
    let mut plotted = 0_usize;
    for frame in 1..=frames {
        let now = frame as f64 * frame_secs;
        session.step(now);
        // What the panels read every frame.
        plotted = plotted.max(session.pipeline().plot_trace(window_secs).len());
        std::hint::black_box(session.ghosts());
        std::hint::black_box(session.readout_input());
        std::hint::black_box(session.status());
        if frame % frames_per_minute == 0 || frame == frames {
            let line = verdict.minute(now / 60.0, start.elapsed().as_secs_f64(), &session);
            say(&line);
        }
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(note) = &session.note {
        say(&format!("note: {note}"));
    }
    // The plot's window is covered to its start (by the decimated overview where the
    // full-resolution trace is shorter).
    let points = session.pipeline().plot_trace(window_secs);
    let oldest = points.first().map_or(0.0, |p| p.time_secs);
    say(&format!(
        "filter plot: {} points over the last {:.1} s (window {window_secs:.0} s); at most \
         {plotted} in a frame",
        points.len(),
        -oldest
    ));
    if total_secs > window_secs + 2.0 && oldest > -window_secs + 2.0 {
        verdict.failures.push(format!(
            "the plot's {window_secs:.0}-s window starts at {oldest:.1} s only"
        ));
    }
    say(&format!(
        "throughput: {total_secs:.0} simulated s in {wall:.1} wall s = {:.1} simulated s per \
         wall s ({:.0} samples/s)",
        total_secs / wall,
        session.pipeline().samples_total() as f64 / wall
    ));
    let (lines, ok) = verdict.finish(settled_minute(options));
    for line in &lines {
        say(line);
    }
    ok
}
