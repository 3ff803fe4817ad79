//! Saving what is shown as a session file, reopening one, and the outcome of a save dialog.

use crate::loader::{Background, Outcome};
use crate::settings::Settings;

use super::ImulabApp;

impl ImulabApp {
    /// The session file of what is shown: the live samples while live, else the recording
    /// (see [`crate::saved_session`]). `(suggested file name, bytes)`.
    pub fn saved_session_file(&self) -> Option<(String, Vec<u8>)> {
        use crate::saved_session::{
            SAVED_SESSION_SUFFIX, SAVED_SESSION_VERSION, SavedSessionMeta, StoredCalibration,
            saved_session_bytes,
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
        Some((
            format!("{stem}{SAVED_SESSION_SUFFIX}"),
            saved_session_bytes(&samples, &meta),
        ))
    }

    /// Apply a session file's session line once its samples are loaded.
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
        if let Outcome::Failed { name, message } = outcome {
            self.show_error(format!(
                "Could not save {}: {message}",
                name.as_deref().unwrap_or("the file")
            ));
        }
    }
}
