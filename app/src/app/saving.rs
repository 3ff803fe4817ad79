//! Saving what is shown as a session file, reopening one, and the outcome of every save (a
//! session, a live recording, an export): where the file went, or why it was not saved, said
//! above the playback bar and kept as the status's `last_message`.

use crate::loader::{Background, Outcome};
use crate::settings::Settings;

use super::ImulabApp;

impl ImulabApp {
    /// The session file of what is shown: the live samples while live, else the recording
    /// (see [`crate::saved_session`]): the CSV and its sidecar.
    pub fn saved_session_file(&self) -> Option<crate::saved_session::CsvWithSidecar> {
        use crate::saved_session::{
            CsvWithSidecar, SAVED_SESSION_SUFFIX, SAVED_SESSION_VERSION, SavedSessionMeta, Sidecar,
            StoredCalibration, saved_session_bytes,
        };
        let (name, samples, calibration, time_secs) = if let Some(live) = &self.live {
            let pipeline = live.pipeline();
            let samples: Vec<_> = pipeline.history().iter().map(|s| s.sample).collect();
            (
                format!("live {}", live.source().name()),
                samples,
                pipeline.calibration_in_force().cloned(),
                0.0,
            )
        } else {
            let recording = self.recording.as_ref()?;
            (
                recording.name.clone(),
                recording.samples().to_vec(),
                recording.mag_calibration.clone(),
                self.playback.time_secs,
            )
        };
        let meta = SavedSessionMeta {
            imulab_session: SAVED_SESSION_VERSION,
            recording_name: name.clone(),
            playback_time_secs: time_secs,
            calibration: calibration.as_ref().map(StoredCalibration::from),
            settings: Settings {
                playback_speed: self.playback.speed,
                looping: self.playback.looping,
                ..self.settings.clone()
            },
        };
        let stem: String = name
            .trim_end_matches(".gz")
            .trim_end_matches(".csv")
            .trim_end_matches(".imulab")
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let file_name = format!("{stem}{SAVED_SESSION_SUFFIX}");
        Some(CsvWithSidecar {
            sidecar: Sidecar::for_session(&file_name, samples.len(), meta),
            csv: saved_session_bytes(&samples),
            file_name,
        })
    }

    /// Where the last save went (`name: saved to PATH, …`), once one succeeded.
    pub fn last_saved(&self) -> Option<&str> {
        self.last_saved.as_deref()
    }

    /// Save a CSV and its sidecar (a saved session, a live recording): a dialog natively, two
    /// downloads in the browser; the outcome says where they went.
    pub(super) fn save_with_sidecar(
        &mut self,
        files: crate::saved_session::CsvWithSidecar,
        ctx: &egui::Context,
    ) {
        if let Some(bg) = crate::platform::save_with_sidecar(ctx, files) {
            self.saving = Some(bg);
        }
    }

    /// Apply a recording's sidecar once its samples are loaded: a saved session's position and
    /// settings, or the calibration in force of a live recording.
    pub(super) fn apply_sidecar(&mut self, sidecar: crate::saved_session::Sidecar) {
        if let Some(meta) = sidecar.session {
            self.apply_saved_session(meta);
            return;
        }
        let calibration = sidecar
            .calibration
            .as_ref()
            .map(crate::saved_session::StoredCalibration::to_calibration);
        match (calibration, &mut self.recording) {
            (Some(Ok(c)), Some(recording)) => recording.set_mag_calibration(Some(c)),
            (Some(Err(e)), _) => {
                self.show_error(format!("The sidecar's calibration was not applied: {e}"));
            }
            _ => {}
        }
    }

    /// Apply a saved session once its samples are loaded.
    pub(super) fn apply_saved_session(&mut self, meta: crate::saved_session::SavedSessionMeta) {
        let connect = self.settings.connect.clone();
        self.settings = meta.settings;
        self.settings.connect = connect;
        self.playback = self.settings.playback();
        let mut problem = None;
        if let Some(recording) = &mut self.recording {
            recording.name = meta.recording_name;
            let calibration = match meta
                .calibration
                .as_ref()
                .map(crate::saved_session::StoredCalibration::to_calibration)
            {
                Some(Ok(c)) => Some(c),
                Some(Err(e)) => {
                    problem = Some(format!("The session's calibration was not applied: {e}"));
                    None
                }
                None => None,
            };
            recording.set_mag_calibration(calibration);
            let duration = recording.duration_secs;
            // Reopened where it was saved, paused there (Space plays on).
            self.playback.seek(meta.playback_time_secs, duration);
            self.playback.playing = false;
        }
        if let Some(message) = problem {
            self.show_error(message);
        }
    }

    pub(super) fn poll_saving(&mut self) {
        let Some(outcome) = self.saving.as_ref().and_then(Background::poll) else {
            return;
        };
        self.saving = None;
        let (text, failed) = match outcome {
            Outcome::Saved { name, message } => {
                // The live panel says where a recording went, too.
                if let Some(live) = &mut self.live {
                    live.set_note(format!("{name}: {message}"));
                }
                self.last_saved = Some(format!("{name}: {message}"));
                (format!("{name}: {message}"), false)
            }
            Outcome::Failed { name, message } => {
                let text = format!(
                    "Could not save {}: {message}",
                    name.as_deref().unwrap_or("the file")
                );
                if let Some(live) = &mut self.live {
                    live.set_note(text.clone());
                }
                self.show_error(text.clone());
                (text, true)
            }
            // A closed save dialog: nothing was saved, and the user knows.
            _ => return,
        };
        self.post_notice(text, failed);
    }

    /// Show `text` above the playback bar for a few seconds; it stays the status's
    /// `last_message` until the next one.
    pub(super) fn post_notice(&mut self, text: String, failed: bool) {
        log::info!("{text}");
        self.playback.notice = Some(crate::playback::Notice {
            text,
            failed,
            posted_at_secs: self.last_time_secs,
        });
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable as _;

    use super::ImulabApp;
    use crate::loader::{Background, Outcome};
    use crate::playback::Notice;

    /// The app with a save that has just ended in `outcome`, a frame later.
    fn saved(outcome: Outcome) -> Harness<'static, ImulabApp> {
        let mut h = Harness::builder()
            .with_size(egui::vec2(1366.0, 768.0))
            .build_ui_state(
                |ui, app: &mut ImulabApp| app.ui_contents(ui),
                ImulabApp::new_for_tests(),
            );
        h.run_steps(2);
        let background = Background::default();
        background.finish(outcome);
        h.state_mut().saving = Some(background);
        h.run_steps(2);
        h
    }

    #[test]
    fn a_save_says_on_screen_and_in_the_status_where_the_file_went() {
        let mut h = saved(Outcome::Saved {
            name: "demo.imulab.csv".to_owned(),
            message: "saved to /home/me/demo.imulab.csv".to_owned(),
        });
        let text = "demo.imulab.csv: saved to /home/me/demo.imulab.csv";
        h.get_by_label(text);
        let status = h.state().status();
        assert_eq!(status.last_message.as_deref(), Some(text));
        assert!(status.last_error.is_none());
        // Gone from the screen after a few seconds (frames of 0.25 s); the status keeps it.
        let frames = (Notice::SHOWN_SECS / 0.25).ceil() as usize + 2;
        h.run_steps(frames);
        assert!(h.query_by_label(text).is_none());
        assert_eq!(h.state().status().last_message.as_deref(), Some(text));
    }

    #[test]
    fn a_download_says_its_name() {
        let h = saved(Outcome::Saved {
            name: "imulab-live-1.csv".to_owned(),
            message: "downloaded as imulab-live-1.csv".to_owned(),
        });
        h.get_by_label("imulab-live-1.csv: downloaded as imulab-live-1.csv");
    }

    #[test]
    fn a_failed_save_says_why_and_a_closed_dialog_says_nothing() {
        let h = saved(Outcome::Failed {
            name: Some("cal.json".to_owned()),
            message: "/ro/cal.json: read-only file system".to_owned(),
        });
        let text = "Could not save cal.json: /ro/cal.json: read-only file system";
        let status = h.state().status();
        assert_eq!(status.last_message.as_deref(), Some(text));
        assert_eq!(status.last_error.as_deref(), Some(text));
        assert!(h.query_all_by_label(text).count() >= 1);

        let h = saved(Outcome::Cancelled);
        assert!(h.state().status().last_message.is_none());
    }
}
