//! What the filter panel draws from: the recording's filter job at the playback position, or
//! the live pipeline's latest state.

use crate::loaded_recording::LoadedRecording;
use crate::panels;

use super::ImulabApp;

impl ImulabApp {
    /// What the filter panel is drawing from now: the running filters' state, the plots'
    /// trace and the true gyro bias where it is known (tests check the panel's input with it).
    pub fn filters_input(&self) -> panels::filters::FiltersInput {
        filters_input(
            self.recording.as_ref(),
            self.live.as_ref(),
            self.playback.time_secs,
            self.settings.plot_window_secs,
        )
    }
}

/// What the filter panel shows: the recording's job at the playback position, or the live
/// pipeline's latest state; the plots' window is `window_secs` wide.
pub(super) fn filters_input(
    recording: Option<&LoadedRecording>,
    live: Option<&crate::live::LiveSession>,
    playback_time_secs: f64,
    window_secs: f64,
) -> panels::filters::FiltersInput {
    use panels::filters::FiltersInput;
    let window_secs = if window_secs.is_finite() {
        window_secs.clamp(1.0, 600.0)
    } else {
        10.0
    };
    if let Some(live) = live {
        let p = live.pipeline();
        let bank = p.filters();
        return FiltersInput {
            parameters: bank.parameters(),
            internals: bank.internals(),
            current: p.trace().back().copied(),
            // The last `window_secs`: full resolution, and the run's decimated overview where
            // the window reaches further back (600 s at 1 kHz).
            trace: p.plot_trace(window_secs),
            now_secs: 0.0,
            window: (-window_secs, 0.0),
            notes: bank.notes().to_vec(),
            progress: 1.0,
            device_orientation: matches!(
                p.shown_orientation(),
                crate::live::ShownOrientation::Device(_)
            ),
            true_gyro_bias_rad_per_s: live
                .source()
                .as_sim()
                .map(|sim| sim.gyro_bias_rad_per_s().into()),
        };
    }
    let Some(recording) = recording else {
        let bank =
            crate::orientation::FilterBank::new(&crate::orientation::FilterChoice::default());
        return FiltersInput {
            parameters: bank.parameters(),
            internals: Vec::new(),
            current: None,
            trace: Vec::new(),
            now_secs: 0.0,
            window: (0.0, window_secs),
            notes: Vec::new(),
            progress: 1.0,
            device_orientation: false,
            true_gyro_bias_rad_per_s: None,
        };
    };
    let job = &recording.orientation;
    let bank = job.bank();
    let all = job.trace();
    let index = recording.index_at(playback_time_secs);
    let window_secs = window_secs.min(recording.duration_secs.max(1.0));
    let t0 = (playback_time_secs - 0.5 * window_secs).max(0.0);
    let t1 = t0 + window_secs;
    let start = recording.start_secs;
    let i0 = all.partition_point(|p| p.time_secs - start < t0);
    let i1 = all.partition_point(|p| p.time_secs - start <= t1);
    let trace = all
        .get(i0..i1.max(i0))
        .unwrap_or_default()
        .iter()
        .map(|p| crate::orientation::TracePoint {
            time_secs: p.time_secs - start,
            ..*p
        })
        .collect();
    FiltersInput {
        parameters: bank.parameters(),
        internals: bank.internals(),
        current: all.get(index).copied(),
        trace,
        now_secs: playback_time_secs,
        window: (t0, t1),
        notes: bank.notes().to_vec(),
        progress: job.fraction(),
        device_orientation: job.has_device_orientations(),
        true_gyro_bias_rad_per_s: recording.true_gyro_bias_rad_per_s,
    }
}
