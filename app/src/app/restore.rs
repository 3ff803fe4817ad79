//! An unfinished journal of an earlier run: looking for it, offering it (a modal prompt),
//! restoring it as a recording; and the calibration in force handed to the platform (the
//! browser's panic overlay offers it for download with the journal).

use crate::live::journal::{JournalFactory, JournalMeta, JournalStore, Pending};

use super::ImulabApp;

/// An unfinished journal of an earlier run: looking for it, offering it, restoring it.
pub(super) enum Restore {
    /// The store is looking (the browser answers asynchronously).
    Checking(Box<dyn JournalStore>),
    /// The prompt is shown.
    Offered(Box<dyn JournalStore>, JournalMeta),
    /// Reading the journal's bytes.
    Reading(Box<dyn JournalStore>, JournalMeta),
    /// The bytes are being parsed as the recording `meta.restored_name()`.
    Parsing(Box<dyn JournalStore>, JournalMeta),
    /// Answered; what the status says.
    Done(crate::bridge::RestoreStatus),
}

impl Restore {
    pub(super) fn status(&self) -> crate::bridge::RestoreStatus {
        let (state, meta) = match self {
            Self::Checking(_) => {
                return crate::bridge::RestoreStatus {
                    state: "checking".to_owned(),
                    ..Default::default()
                };
            }
            Self::Done(status) => return status.clone(),
            Self::Offered(_, m) => ("offered", m),
            Self::Reading(_, m) | Self::Parsing(_, m) => ("loading", m),
        };
        restore_status(state, meta, None)
    }
}

fn restore_status(
    state: &str,
    meta: &JournalMeta,
    message: Option<String>,
) -> crate::bridge::RestoreStatus {
    crate::bridge::RestoreStatus {
        state: state.to_owned(),
        source: meta.source.clone(),
        samples: meta.samples,
        duration_secs: meta.duration_secs(),
        started_unix_ms: meta.started_unix_ms,
        name: meta.restored_name(),
        message,
    }
}

impl ImulabApp {
    /// Journal live recordings through stores from `factory` (the app started by eframe uses
    /// the platform's: a file natively, `IndexedDB` in the browser; tests pass their own), and
    /// look for an unfinished journal of an earlier run to offer. `None`: no journal.
    pub fn set_journal_factory(&mut self, factory: Option<JournalFactory>) {
        self.restore = factory.as_ref().and_then(|f| f()).map(Restore::Checking);
        self.journal_factory = factory;
        self.step_restore();
    }

    /// Whether the restore prompt is shown.
    pub fn restore_offered(&self) -> bool {
        matches!(self.restore, Some(Restore::Offered(..)))
    }

    /// Answer the restore prompt: restore the journal as a recording, or discard it (ignored
    /// when no prompt is shown).
    pub fn answer_restore(&mut self, restore: bool) {
        let Some(Restore::Offered(mut store, meta)) = self.restore.take() else {
            return;
        };
        self.restore = Some(if restore {
            store.start_load();
            Restore::Reading(store, meta)
        } else {
            store.clear();
            Restore::Done(restore_status("discarded", &meta, None))
        });
        self.step_restore();
    }

    /// Advance the restore check and load (each frame).
    pub(super) fn step_restore(&mut self) {
        match self.restore.take() {
            Some(Restore::Checking(mut store)) => {
                self.restore = match store.pending() {
                    Pending::Checking => Some(Restore::Checking(store)),
                    Pending::None => None,
                    Pending::Found(meta) => Some(Restore::Offered(store, *meta)),
                };
            }
            Some(Restore::Reading(mut store, meta)) => {
                self.restore = Some(match store.poll_load() {
                    None => Restore::Reading(store, meta),
                    Some(Ok(bytes)) => {
                        // Rows `Time (s),W,X,Y,Z` alone could be a reference: say what they are.
                        if meta.kind == "orientations" {
                            self.sidecar_for_next_load(crate::saved_session::Sidecar::new(
                                crate::saved_session::SIDECAR_KIND_ORIENTATIONS,
                                &meta.restored_name(),
                            ));
                        }
                        self.load_bytes(
                            meta.restored_name(),
                            crate::live::journal::journal_bytes(bytes),
                        );
                        Restore::Parsing(store, meta)
                    }
                    Some(Err(e)) => {
                        self.show_error(format!("Could not restore the live recording: {e}"));
                        Restore::Done(restore_status("failed", &meta, Some(e)))
                    }
                });
            }
            other => self.restore = other,
        }
    }

    /// A load finished: if it was the restored journal's, re-apply its calibration and let
    /// the store remove (or keep) the journal. `loaded`: whether it gave a recording.
    pub(super) fn finish_restore(&mut self, name: &str, loaded: Result<(), &str>) {
        let Some(Restore::Parsing(mut store, meta)) = self.restore.take() else {
            return;
        };
        if meta.restored_name() != name {
            self.restore = Some(Restore::Parsing(store, meta));
            return;
        }
        let status = match loaded {
            Ok(()) => {
                let mut problem = None;
                if let Some(recording) = &mut self.recording {
                    match meta
                        .calibration
                        .as_ref()
                        .map(crate::saved_session::StoredCalibration::to_calibration)
                    {
                        Some(Ok(c)) => recording.set_mag_calibration(Some(c)),
                        Some(Err(e)) => problem = Some(e),
                        None => {}
                    }
                }
                if let Some(e) = problem {
                    self.show_error(format!(
                        "The live recording was restored, its calibration was not: {e}"
                    ));
                }
                // A recording started since then journals to the same store: leave it be.
                let recording = self.live.as_ref().is_some_and(|l| l.recorder().is_some());
                let kept = if recording {
                    None
                } else {
                    store.keep_restored()
                };
                restore_status("restored", &meta, kept)
            }
            Err(e) => restore_status("failed", &meta, Some(e.to_owned())),
        };
        self.restore = Some(Restore::Done(status));
    }

    /// The restore prompt (a modal window) while a journal is offered; the answer, if given.
    pub(super) fn restore_prompt(&self, ctx: &egui::Context) -> Option<bool> {
        use crate::live::journal::{DISCARD_LABEL, RESTORE_HEADING, RESTORE_LABEL};
        let Some(Restore::Offered(_, meta)) = &self.restore else {
            return None;
        };
        let mut answer = None;
        let now = crate::platform::unix_time_ms();
        egui::Modal::new(egui::Id::unique("restore_journal")).show(ctx, |ui| {
            ui.set_max_width(460.0);
            ui.heading(RESTORE_HEADING);
            ui.label(
                "imulab was closed (or stopped) while a live recording was running. What was \
                 recorded up to the last second was kept:",
            );
            ui.add_space(4.0);
            for line in meta.describe(now) {
                ui.label(line);
            }
            ui.add_space(4.0);
            ui.label(
                "Restore opens it as a recording (replay it with the playback bar, save it with \
                 Save session); Discard deletes it.",
            );
            ui.add_space(6.0);
            ui.horizontal(|ui| {
                if ui.button(RESTORE_LABEL).clicked() {
                    answer = Some(true);
                }
                if ui.button(DISCARD_LABEL).clicked() {
                    answer = Some(false);
                }
            });
        });
        answer
    }

    /// Hand the calibration in force to the platform when it changed (the browser's panic
    /// overlay offers it for download with the journaled recording).
    pub(super) fn note_calibration(&mut self) {
        let current = match &self.live {
            Some(live) => live.pipeline().calibration_in_force(),
            None => self
                .recording
                .as_ref()
                .and_then(|s| s.mag_calibration.as_ref()),
        }
        .map(crate::saved_session::StoredCalibration::from);
        if !self.calibration_noted || self.noted_calibration != current {
            let json = current.as_ref().and_then(|c| serde_json::to_string(c).ok());
            crate::platform::note_calibration(json.as_deref());
            self.noted_calibration = current;
            self.calibration_noted = true;
        }
    }

    /// A new live recording replaces the journal an unanswered prompt offered (and one still
    /// being looked for).
    pub(super) fn journal_replaced_by_new_recording(&mut self) {
        if matches!(
            self.restore,
            Some(Restore::Checking(_) | Restore::Offered(..))
        ) {
            self.restore = match self.restore.take() {
                Some(Restore::Offered(_, meta)) => Some(Restore::Done(restore_status(
                    "discarded",
                    &meta,
                    Some("replaced by a new recording".to_owned()),
                ))),
                _ => None,
            };
        }
    }

    /// Whether the restore is waiting for its store (the frame loop keeps repainting).
    pub(super) fn restore_busy(&self) -> bool {
        matches!(
            self.restore,
            Some(Restore::Checking(_) | Restore::Reading(..))
        )
    }
}
