//! Live devices from the app's side: connect, close and the rest of the live actions, the
//! snapshot of live samples the Calibrate mode fits while live, and what the playback bar and
//! the Recording panel show of the live source.
//!
//! Connecting keeps the mode the user is in: the Orientation mode shows the live stream, the
//! Calibrate mode a snapshot of it, the Learn mode stays as it is.

use crate::loaded_recording::LoadedRecording;
use crate::panels::Action;
use crate::playback::LiveShown;

use super::ImulabApp;

/// Label of the button that (re)takes the live samples for the Calibrate mode.
pub const LIVE_SNAPSHOT_LABEL: &str = "Take a new snapshot";

/// The live samples the Calibrate mode fits while live.
pub(super) struct LiveSnapshot {
    /// The samples as a recording (raw magnetometer).
    pub(super) recording: LoadedRecording,
    /// App time it was taken, seconds.
    pub(super) taken_at_secs: f64,
}

impl ImulabApp {
    /// Live devices: connect replaces the live session, close drops it, the rest is the live
    /// session's.
    pub(super) fn apply_live_action(
        &mut self,
        action: &crate::live::LiveAction,
        ctx: &egui::Context,
    ) {
        use crate::live::{LiveAction, LiveSession};
        match action {
            LiveAction::ConnectSim(config) => {
                let mut live = LiveSession::connect_sim(config);
                if let Some(old) = &self.live {
                    live.show_console = old.show_console;
                    live.show_sim_settings = old.show_sim_settings;
                }
                self.live = Some(live);
                self.live_snapshot = None;
            }
            LiveAction::Connect(request) => match LiveSession::open(request) {
                Ok(mut live) => {
                    if let Some(old) = &self.live {
                        live.show_console = old.show_console;
                    }
                    self.live = Some(live);
                    self.live_snapshot = None;
                }
                Err(reason) => {
                    self.show_error(format!(
                        "Cannot connect to {}: {reason}",
                        request.describe()
                    ));
                }
            },
            LiveAction::Close => {
                self.live = None;
                self.live_snapshot = None;
            }
            LiveAction::StartRecording => {
                if let Some(live) = &mut self.live {
                    live.handle(action);
                    if let Some(store) = self.journal_factory.as_ref().and_then(|f| f()) {
                        live.attach_journal(store);
                    }
                    self.journal_replaced_by_new_recording();
                }
            }
            other => {
                let save = self.live.as_mut().and_then(|l| l.handle(other));
                if let Some(files) = save {
                    self.save_with_sidecar(files, ctx);
                }
            }
        }
        self.refresh_live_shown(ctx);
    }

    /// Tell the playback bar and the Recording panel which live source replaces the recording
    /// (none: the recording is back). Once a frame and after every live action.
    pub(super) fn refresh_live_shown(&mut self, ctx: &egui::Context) {
        let shown = self.live.as_ref().map(|live| {
            let pipeline = live.pipeline();
            LiveShown {
                source: live.source().name(),
                connected: live.is_connected(),
                state: live.source().state().label(),
                samples: pipeline.samples_total(),
                rate_hz: pipeline.measured_rate_hz(),
                format: pipeline.format(),
                recording_samples: live.recorder().map(crate::live::Recorder::len),
                device_orientations: pipeline.device_orientations_total(),
            }
        });
        LiveShown::store(ctx, shown.as_ref());
        self.playback.live = shown;
    }

    /// Take the live samples (the pipeline's history, raw magnetometer) as a recording for the
    /// Calibrate mode.
    pub(super) fn take_live_snapshot(&mut self) {
        let Some(live) = &self.live else { return };
        // The old snapshot goes first (it is replaced either way): at 1 kHz a snapshot of the
        // 10-minute history, as a recording with its orientation job and cloud, is ≈ 140 MB
        // (RELIABILITY.md, "Soak"), and two at once would double the peak.
        self.live_snapshot = None;
        let samples: Vec<_> = live.pipeline().history().iter().map(|s| s.sample).collect();
        let name = format!("live snapshot ({} samples)", samples.len());
        // The recorder's CSV and core's parser: the same recording a saved live file gives,
        // with its rate and sensor analysis (a few ms per 10,000 samples; on request only).
        let bytes = crate::live::recording_bytes(&samples);
        match imulab_core::formats::parse_bytes(
            &bytes,
            &imulab_core::formats::ParseOptions::default(),
        ) {
            Ok(recording) => {
                self.generation += 1;
                let taken_at_secs = self.last_time_secs;
                self.live_snapshot = Some(LiveSnapshot {
                    recording: LoadedRecording::new(name, recording, self.generation),
                    taken_at_secs,
                });
            }
            Err(e) => {
                // No samples yet (or none with a magnetometer): say so in the strip.
                self.live_snapshot = None;
                log::info!("live snapshot: {e}");
            }
        }
    }

    /// The strip above the Calibrate mode while live: what the calibration is computed from.
    pub(super) fn live_snapshot_strip(&self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        egui::Panel::top("live_snapshot_strip").show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                ui.colored_label(egui::Color32::from_rgb(220, 60, 60), "LIVE");
                match &self.live_snapshot {
                    Some(snapshot) => {
                        let age = (self.last_time_secs - snapshot.taken_at_secs).max(0.0);
                        ui.label(format!(
                            "Calibrating a snapshot of {} live samples, taken {age:.0} s ago; \
                             \"Apply to orientation\" applies it to the live stream (and Send Cal \
                             sends it).",
                            snapshot.recording.samples().len()
                        ));
                    }
                    None => {
                        ui.label("No live samples yet: tumble the device, then take a snapshot.");
                    }
                }
                if ui
                    .button(LIVE_SNAPSHOT_LABEL)
                    .on_hover_text("Fit the samples that arrived since connecting")
                    .clicked()
                {
                    actions.push(Action::TakeLiveSnapshot);
                }
            });
        });
    }
}
