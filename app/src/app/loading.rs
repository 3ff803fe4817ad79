//! Opening recordings: a file picked, dropped or at a path, bytes from the embedder, the
//! embedded demo, a reference orientation beside the recording; the load's progress strip.

use crate::loaded_recording::LoadedRecording;
use crate::loader::{BYTES_PER_FRAME, Background, ChunkedLoad, Outcome};
use crate::saved_session::Sidecar;
use crate::{demo, platform};

use super::ImulabApp;

/// A load in progress.
pub(super) enum Loading {
    /// Bytes in memory, parsed a chunk per frame.
    Chunked(ChunkedLoad),
    /// Work running outside the frame loop (a thread, a browser callback).
    Background(Background),
}

/// A sidecar (`FILE.csv.json`) opened or dropped on its own, as the browser hands over the
/// files opened together one by one: it waits for the recording it goes with.
#[derive(Default)]
pub(super) struct SidecarSlot {
    /// Read: applied to the recording loading now, else the next one loaded.
    pending: Option<Sidecar>,
    /// A dropped sidecar being read (the browser reads dropped files asynchronously).
    reading: Option<Background>,
}

impl ImulabApp {
    /// Start loading the recording at `path` (read and parsed in the background natively; a no-op
    /// in the browser, which has no paths).
    pub fn load_path(&mut self, path: std::path::PathBuf, ctx: &egui::Context) {
        if let Some(bg) = platform::load_path(path, ctx) {
            self.loading = Some(Loading::Background(bg));
        }
    }

    /// Start loading `bytes` as a recording named `name` (parsed a chunk per frame). A sidecar
    /// (`FILE.csv.json`, see [`crate::saved_session::Sidecar`]) is kept for the recording it goes
    /// with instead: the one loading, else the one loaded, else the next one.
    pub fn load_bytes(&mut self, name: String, bytes: Vec<u8>) {
        if Sidecar::looks_like(&name, &bytes) {
            self.use_sidecar(&name, Sidecar::from_json(&bytes));
            return;
        }
        self.loading = Some(Loading::Chunked(ChunkedLoad::new(name, bytes)));
    }

    /// Give the next recording loaded `sidecar` (what it is, when its bytes cannot say: a
    /// restored journal of device orientations).
    pub(super) fn sidecar_for_next_load(&mut self, sidecar: Sidecar) {
        self.sidecar.pending = Some(sidecar);
    }

    /// A sidecar opened on its own: applied to the loaded recording when it is the one the
    /// sidecar names and no other is loading; else kept for the next recording loaded (the
    /// browser hands files opened together over one by one, in any order).
    fn use_sidecar(&mut self, name: &str, sidecar: Result<Sidecar, String>) {
        match sidecar {
            Err(e) => self.show_error(format!("Could not use {name}: {e}")),
            Ok(sidecar) => {
                let csv_name = name.strip_suffix(".json").unwrap_or(name);
                let its_recording = self
                    .recording
                    .as_ref()
                    .is_some_and(|r| r.name == sidecar.file || r.name == csv_name);
                if self.loading.is_none() && its_recording {
                    self.sidecar.pending = None;
                    self.apply_sidecar(sidecar);
                } else {
                    self.sidecar.pending = Some(sidecar);
                }
            }
        }
    }

    /// Use this magnetometer calibration for the loaded recording's orientation (`None`: raw
    /// readings), as the Calibrate mode's "Apply to orientation" does.
    pub fn set_mag_calibration(
        &mut self,
        calibration: Option<imulab_core::calibration::MagCalibration>,
    ) {
        if let Some(recording) = &mut self.recording {
            recording.set_mag_calibration(calibration);
        }
    }

    /// Load the embedded demo recording at once (it is small) and play it from the start.
    pub fn load_demo(&mut self) {
        if !demo::has_demo() {
            return;
        }
        let outcome = ChunkedLoad::new(demo::DEMO_NAME.to_owned(), demo::bytes()).run_to_end();
        self.loading = None;
        self.handle_outcome(outcome);
        if let Some(recording) = &mut self.recording {
            // The demo plays calibrated: its magnetometer has the simulator's hard and soft
            // iron, which raw would turn every filter's heading far off its truth (calibrated,
            // the default filter stays within 2°: `app/tests/ui_reference.rs`). The
            // calibration is the recording's own fit with the Calibrate mode's default options,
            // exactly what Calibrate → Apply gives (and "Use raw readings" there takes it back).
            if let Some(calibration) = default_fit(recording) {
                recording.set_mag_calibration(Some(calibration));
            }
            while !recording.orientation.is_done() {
                recording.step_orientation();
            }
            // The simulator's truth of the demo: the error plots with no file at all.
            if let Some(rows) = crate::reference::demo_truth(recording.samples()) {
                // The samples are the simulator's (checked): its gyro bias is the truth too.
                recording.true_gyro_bias_rad_per_s =
                    Some(demo::demo_sim_config().gyro_bias_rad_per_s.into());
                match crate::reference::ReferenceTrack::new(
                    crate::reference::DEMO_TRUTH_NAME,
                    rows,
                    recording.samples(),
                    crate::reference::FrameChoice::Fixed(imulab_core::filter::EarthFrame::Ned),
                ) {
                    Ok(track) => recording.set_reference(Some(track)),
                    Err(e) => log::warn!("demo truth: {e}"),
                }
            }
        }
        self.playback.playing = true;
    }

    /// Use `bytes` as the reference orientation of the loaded recording (BROAD's truth, an
    /// orientation CSV; see [`crate::reference`]); a failure shows in the banner.
    pub fn load_reference(&mut self, name: &str, bytes: &[u8]) {
        let result = match &mut self.recording {
            Some(recording) => recording.load_reference(name, bytes),
            None => Err("open a recording first: a reference is compared with one".to_owned()),
        };
        if let Err(e) = result {
            self.show_error(format!("Could not use {name} as the reference: {e}"));
        }
    }

    pub(super) fn loading_strip(&self, ui: &mut egui::Ui) {
        let Some((name, fraction)) = self.loading_progress() else {
            return;
        };
        egui::Panel::top("loading").show(ui, |ui| {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.add(
                    egui::ProgressBar::new(fraction as f32)
                        .text(format!("Loading {name}… {:.0}%", fraction * 100.0)),
                );
            });
        });
    }

    pub(super) fn loading_progress(&self) -> Option<(String, f64)> {
        match self.loading.as_ref()? {
            Loading::Chunked(load) => Some((load.name().to_owned(), load.fraction())),
            Loading::Background(bg) => bg.progress(),
        }
    }

    pub(super) fn poll_reference_pick(&mut self) {
        let Some(outcome) = self.reference_pick.as_ref().and_then(Background::poll) else {
            return;
        };
        self.reference_pick = None;
        match outcome {
            Outcome::Bytes { name, bytes } => self.load_reference(&name, &bytes),
            Outcome::Failed { message, .. } => {
                self.show_error(format!("Could not load the reference: {message}"));
            }
            Outcome::Recording { .. }
            | Outcome::Reference { .. }
            | Outcome::Cancelled
            | Outcome::Saved { .. } => {}
        }
    }

    pub(super) fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        let is_json = |f: &egui::DroppedFileHandle| {
            f.path()
                .to_string_lossy()
                .to_ascii_lowercase()
                .ends_with(".json")
        };
        let (sidecars, recordings): (Vec<_>, Vec<_>) = dropped.into_iter().partition(is_json);
        // One recording at a time: the last dropped file wins.
        if let Some(file) = recordings.into_iter().last()
            && let Some(bg) = platform::load_dropped(file, ctx)
        {
            self.loading = Some(Loading::Background(bg));
        }
        // A sidecar dropped with it (or alone) goes with it.
        if let Some(file) = sidecars.into_iter().last() {
            #[cfg(not(target_arch = "wasm32"))]
            {
                let name = platform::file_name(file.path());
                self.use_sidecar(&name, file.bytes().and_then(|b| Sidecar::from_json(&b)));
            }
            // The browser reads dropped files asynchronously: as bytes, polled below.
            #[cfg(target_arch = "wasm32")]
            {
                self.sidecar.reading = platform::load_dropped(file, ctx);
            }
        }
    }

    pub(super) fn step_loading(&mut self) {
        if let Some(outcome) = self.sidecar.reading.as_ref().and_then(Background::poll) {
            self.sidecar.reading = None;
            match outcome {
                Outcome::Bytes { name, bytes } => {
                    self.use_sidecar(&name, Sidecar::from_json(&bytes));
                }
                Outcome::Failed { name, message } => self.show_error(format!(
                    "Could not read {}: {message}",
                    name.as_deref().unwrap_or("the sidecar")
                )),
                _ => {}
            }
        }
        let outcome = match self.loading.as_mut() {
            None => return,
            Some(Loading::Chunked(load)) => load.step(BYTES_PER_FRAME),
            Some(Loading::Background(bg)) => bg.poll(),
        };
        if let Some(outcome) = outcome {
            self.loading = None;
            self.handle_outcome(outcome);
        }
    }

    fn handle_outcome(&mut self, outcome: Outcome) {
        // A sidecar opened with the file (the browser hands them over one by one) goes with
        // it: it may make an orientation-only file the recording of device orientations it is.
        let outcome = match (self.sidecar.pending.take(), outcome) {
            (Some(sidecar), o @ (Outcome::Recording { .. } | Outcome::Reference { .. })) => {
                crate::loader::with_sidecar(o, Ok(sidecar))
            }
            (pending, o) => {
                self.sidecar.pending = pending;
                o
            }
        };
        match outcome {
            Outcome::Recording {
                name,
                recording,
                sidecar,
            } => {
                self.generation += 1;
                self.recording = Some(LoadedRecording::new(
                    name.clone(),
                    *recording,
                    self.generation,
                ));
                self.playback.seek(0.0, 0.0);
                self.error = None;
                self.last_error = None;
                self.finish_restore(&name, Ok(()));
                match sidecar.map(|s| *s) {
                    Some(Ok(sidecar)) => self.apply_sidecar(sidecar),
                    Some(Err(message)) => {
                        self.show_error(format!(
                            "The samples loaded, their sidecar (calibration, saved session) did \
                             not: {message}"
                        ));
                    }
                    None => {}
                }
            }
            Outcome::Bytes { name, bytes } => self.load_bytes(name, bytes),
            Outcome::Reference {
                name,
                rows,
                recording,
            } => self.handle_reference_file(name, rows, recording),
            Outcome::Failed { name, message } => {
                if let Some(name) = &name {
                    self.finish_restore(name, Err(&message));
                }
                let message = match name {
                    Some(name) => format!("Could not load {name}: {message}"),
                    None => format!("Could not load the file: {message}"),
                };
                log::warn!("{message}");
                self.error = Some(message.clone());
                self.last_error = Some(message);
            }
            Outcome::Cancelled | Outcome::Saved { .. } => {}
        }
    }

    /// A dropped (or opened) orientation-only file: the reference of the loaded recording when
    /// it has sensor data; else, if the file is a recording of device orientations, that
    /// recording.
    fn handle_reference_file(
        &mut self,
        name: String,
        rows: Vec<imulab_core::formats::ReferenceSample>,
        recording: Option<Box<imulab_core::formats::Recording>>,
    ) {
        let target = self.recording.as_mut().filter(|s| {
            s.samples()
                .iter()
                .any(|x| x.gyro_rad_per_s.is_some() || x.accel_m_per_s2.is_some())
        });
        let result = match target {
            Some(recording) => crate::reference::ReferenceTrack::new(
                &name,
                rows,
                recording.samples(),
                crate::reference::FrameChoice::Auto,
            )
            .map(|track| recording.set_reference(Some(track))),
            None => {
                Err("open its recording first, then load this file as its reference".to_owned())
            }
        };
        match (result, recording) {
            (Ok(()), _) => {
                self.error = None;
            }
            (Err(_), Some(recording)) => self.handle_outcome(Outcome::Recording {
                name,
                recording,
                sidecar: None,
            }),
            (Err(e), None) => {
                self.show_error(format!("{name} is a reference orientation: {e}"));
            }
        }
    }
}

/// The magnetometer calibration the Calibrate mode fits to `recording` with its default options
/// (`None` when the recording has no magnetometer or the fit fails).
pub fn default_fit(
    recording: &LoadedRecording,
) -> Option<imulab_core::calibration::MagCalibration> {
    use crate::calibrate::state::{FitInput, MainFit};
    let input = FitInput::from_recording(recording);
    if input.mag.is_empty() {
        return None;
    }
    MainFit::with_defaults(&input)
        .result
        .ok()
        .map(|report| report.calibration)
}
