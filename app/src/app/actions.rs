//! What the user asks for: the panels' actions and the playback keys.

use crate::panels::Action;
use crate::platform;

use super::ImulabApp;
use super::loading::Loading;

impl ImulabApp {
    pub(super) fn apply_action(&mut self, action: &Action, ctx: &egui::Context) {
        match action {
            Action::OpenRecording => {
                if let Some(bg) = platform::open_recording(ctx) {
                    self.loading = Some(Loading::Background(bg));
                }
            }
            Action::OpenModel => self.model_pick = platform::pick_model_file(ctx),
            Action::ResetModel => {
                self.model = None;
                self.device_view.reset_model();
            }
            Action::LoadDemo => self.load_demo(),
            Action::DismissError => self.error = None,
            Action::Seek(t) => {
                let duration = self.recording.as_ref().map_or(0.0, |s| s.duration_secs);
                self.playback.seek(*t, duration);
            }
            Action::SetMagCalibration(cal) => {
                if let Some(live) = &mut self.live {
                    // While live the Calibrate mode works on a snapshot: its calibration goes
                    // to the live orientation (and is what Send Cal sends).
                    live.set_fixed_calibration(cal.clone());
                    if let Some(snapshot) = &mut self.live_snapshot {
                        snapshot.recording.set_mag_calibration(cal.clone());
                    }
                } else if let Some(recording) = &mut self.recording {
                    recording.set_mag_calibration(cal.clone());
                }
            }
            Action::SetImuCorrection(correction) => {
                if let Some(live) = &mut self.live {
                    live.set_imu_correction(*correction);
                    if let Some(snapshot) = &mut self.live_snapshot {
                        snapshot.recording.set_imu_correction(*correction);
                    }
                } else if let Some(recording) = &mut self.recording {
                    recording.set_imu_correction(*correction);
                }
            }
            Action::TakeLiveSnapshot => self.take_live_snapshot(),
            Action::SaveFile { file_name, bytes } => {
                if let Some(bg) = platform::save_file(ctx, file_name, bytes.clone()) {
                    self.saving = Some(bg);
                }
            }
            Action::SaveSession => match self.saved_session_file() {
                Some(files) => self.save_with_sidecar(files, ctx),
                None => self.show_error("Nothing to save: open a recording or connect".to_owned()),
            },
            Action::Live(live) => self.apply_live_action(live, ctx),
            Action::LoadReference => self.reference_pick = platform::pick_reference_file(ctx),
            Action::ClearReference => {
                if let Some(recording) = &mut self.recording {
                    recording.set_reference(None);
                }
            }
            Action::SetReferenceFrame(choice) => {
                if let Some(loaded) = &mut self.recording
                    && let Some(track) = &mut loaded.reference
                {
                    track.set_frame(*choice, &loaded.recording.samples);
                    track.update(&loaded.orientation);
                }
            }
        }
    }

    pub(super) fn handle_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let Some(recording) = &self.recording else {
            return;
        };
        let duration = recording.duration_secs;
        let step_secs = recording
            .rate_hz
            .map_or(0.01, |r| 1.0 / r.max(1e-3))
            .max(1e-4);
        ctx.input(|i| {
            if i.key_pressed(egui::Key::Space) {
                self.playback.toggle(duration);
            }
            if i.key_pressed(egui::Key::ArrowRight) {
                let t = self.playback.time_secs + step_secs;
                self.playback.seek(t, duration);
            }
            if i.key_pressed(egui::Key::ArrowLeft) {
                let t = self.playback.time_secs - step_secs;
                self.playback.seek(t, duration);
            }
            if i.key_pressed(egui::Key::Home) {
                self.playback.seek(0.0, duration);
            }
            if i.key_pressed(egui::Key::End) {
                self.playback.seek(duration, duration);
            }
        });
    }
}
