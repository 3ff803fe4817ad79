//! The embedder's side of the app: the bridge's commands in, the status out (see
//! [`crate::bridge`]).

use crate::bridge::{Command, Status};
use crate::settings::Mode;

use super::ImulabApp;
use super::restore::Restore;

impl ImulabApp {
    pub(super) fn handle_commands(&mut self, ctx: &egui::Context) {
        for command in self.bridge.take_commands() {
            let duration = self.recording.as_ref().map_or(0.0, |s| s.duration_secs);
            match command {
                Command::LoadBytes { name, bytes } => self.load_bytes(name, bytes),
                Command::LoadModel { name, bytes } => self.apply_model(name, &bytes),
                Command::LoadReference { name, bytes } => self.load_reference(&name, &bytes),
                Command::SetPlaying { playing } => self.playback.playing = playing,
                Command::Seek { time_secs } => self.playback.seek(time_secs, duration),
                Command::SetSpeed { speed } => self.playback.set_speed(speed),
                Command::SetMode { name } => {
                    match Mode::ALL
                        .into_iter()
                        .find(|m| m.label().eq_ignore_ascii_case(name.trim()))
                    {
                        Some(mode) => self.settings.mode = mode,
                        None => self.show_error(format!(
                            "Unknown mode {name:?}: use Orientation, Calibrate or Learn"
                        )),
                    }
                }
                Command::Live(action) => self.apply_live_action(&action, ctx),
                Command::Restore { restore } => self.answer_restore(restore),
            }
        }
        self.refresh_live_shown(ctx);
    }

    /// The status as the embedder sees it.
    pub fn status(&self) -> Status {
        let q = self.current_earth_from_body();
        let (name, samples, rate_hz, duration_secs, warnings) = match &self.recording {
            Some(s) => (
                Some(s.name.clone()),
                s.samples().len(),
                s.rate_hz,
                s.duration_secs,
                s.recording.warnings.clone(),
            ),
            None => (None, 0, None, 0.0, Vec::new()),
        };
        Status {
            file_name: name,
            samples,
            rate_hz,
            duration_secs,
            playback_time_secs: self.playback.time_secs,
            playing: self.playback.playing,
            playback_speed: self.playback.speed,
            // The canonical sign, w ≥ 0, as the readouts show it.
            quaternion_wxyz: imulab_core::rotation::quat_to_wxyz(
                &imulab_core::rotation::canonical(&q),
            ),
            loading_progress: self.loading_progress().map(|(_, f)| f),
            last_error: self.last_error.clone(),
            warnings,
            frame_count: self.frame_count,
            cpu_ms_per_frame: self.cpu_ms_per_frame,
            mode: self.settings.mode.label().to_owned(),
            live: self.live.as_ref().map(crate::live::LiveSession::status),
            reference: self
                .recording
                .as_ref()
                .and_then(|s| s.reference.as_ref())
                .map(reference_status),
            restore: self.restore.as_ref().map(Restore::status),
            last_message: self.playback.notice.as_ref().map(|n| n.text.clone()),
        }
    }

    pub(super) fn publish_status(&self) {
        self.bridge.publish(self.status());
    }
}

/// The reference and its scores as the embedder sees them.
fn reference_status(track: &crate::reference::ReferenceTrack) -> crate::bridge::ReferenceStatus {
    crate::bridge::ReferenceStatus {
        name: track.name.clone(),
        rows: track.rows(),
        samples: track.scored_samples(),
        frame: track.frame().name().to_owned(),
        rmse: track
            .scores()
            .iter()
            .filter_map(|s| {
                let e = s.errors?;
                Some(crate::bridge::ReferenceRmse {
                    filter: s.label.clone(),
                    six_d: s.six_d,
                    samples: e.samples,
                    total_deg: e.total_rms_rad.to_degrees(),
                    heading_deg: e.heading_rms_rad.to_degrees(),
                    inclination_deg: e.inclination_rms_rad.to_degrees(),
                })
            })
            .collect(),
    }
}
