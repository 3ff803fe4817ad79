//! Loading recordings without freezing the UI.
//!
//! Two paths, one result:
//! - [`ChunkedLoad`]: bytes already in memory (the demo, a file dropped in the browser,
//!   `window.imulab.loadBytes`) are fed to the core's incremental parser a few megabytes per
//!   frame, on every target.
//! - [`Background`]: work a platform action started elsewhere (a native thread that shows the
//!   file dialog and reads + parses the file, a browser file picker callback) reports progress
//!   and its [`Outcome`] through a shared slot the app polls each frame.

// Bytes from devices and files reach this module: no indexing; tests may index.
#![cfg_attr(not(test), warn(clippy::indexing_slicing))]

use std::sync::{Arc, Mutex, PoisonError};

use imulab_core::formats::{ParseOptions, Recording, StreamParser};

use crate::saved_session::{SavedSessionSniffer, Sidecar};

/// Bytes fed to the parser per frame for in-memory loads: about 25,000 x-io rows, ~12 ms at the
/// parser's ≥ 2 M rows/s, so the UI stays responsive even in the browser.
pub const BYTES_PER_FRAME: usize = 2 << 20;

/// Chunk size used when reading a file from disk.
pub const READ_CHUNK_BYTES: usize = 1 << 20;

/// How a load ended.
#[derive(Debug)]
pub enum Outcome {
    /// A parsed recording.
    Recording {
        /// File name shown to the user.
        name: String,
        /// The recording (boxed: it is large and outcomes move through shared slots).
        recording: Box<Recording>,
        /// The file's sidecar (read from beside it natively, see [`with_sidecar_beside`]), or
        /// an older session file's session line (`Err`: there is one, but it could not be
        /// read; the samples loaded anyway).
        sidecar: Option<Box<Result<Sidecar, String>>>,
    },
    /// Raw bytes still to be handled by the app (a picked file in the browser, a model file).
    Bytes {
        /// File name shown to the user.
        name: String,
        /// The file's bytes.
        bytes: Vec<u8>,
    },
    /// The load failed; `message` is one line for the user.
    Failed {
        /// File name, if known.
        name: Option<String>,
        /// What went wrong.
        message: String,
    },
    /// An orientation-only file (quaternion columns, no sensor data): a reference for the
    /// loaded recording ([`crate::reference`]), or, with none, a recording of device
    /// orientations when it is one (the live recorder's layout).
    Reference {
        /// File name shown to the user.
        name: String,
        /// The rows as [`imulab_core::formats::parse_reference`] reads them.
        rows: Vec<imulab_core::formats::ReferenceSample>,
        /// The same file as a recording of device orientations, if it reads as one.
        recording: Option<Box<Recording>>,
    },
    /// The user closed the dialog without choosing a file.
    Cancelled,
    /// A save went through; `message` says where the file went, for the user.
    Saved {
        /// The file's name.
        name: String,
        /// Where it went (`saved to /home/me/x.csv, its sidecar x.csv.json beside it`).
        message: String,
    },
}

/// The outcome of a parser that has been fed a whole file named `name`.
pub fn finish_outcome(mut parser: Parser, name: String) -> Outcome {
    let reference = parser.take_reference();
    let saved_session = parser.take_saved_session();
    match (parser.finish(), reference) {
        (Ok(recording), Some(rows)) => Outcome::Reference {
            name,
            rows,
            recording: Some(Box::new(recording)),
        },
        (Ok(recording), None) => {
            let samples = recording.samples.len();
            Outcome::Recording {
                sidecar: saved_session.map(|session| {
                    Box::new(session.map(|meta| Sidecar::for_session(&name, samples, meta)))
                }),
                name,
                recording: Box::new(recording),
            }
        }
        (Err(_), Some(rows)) => Outcome::Reference {
            name,
            rows,
            recording: None,
        },
        (Err(message), None) => Outcome::Failed {
            name: Some(name),
            message,
        },
    }
}

#[derive(Default)]
struct BackgroundState {
    name: Option<String>,
    fraction: Option<f64>,
    outcome: Option<Outcome>,
}

/// A handle on work running outside the frame loop. Cheap to clone; one side reports, the app
/// polls.
#[derive(Clone, Default)]
pub struct Background {
    shared: Arc<Mutex<BackgroundState>>,
}

impl Background {
    /// Worker side: report the file name and the fraction done (0..=1).
    pub fn report_progress(&self, name: &str, fraction: f64) {
        let mut state = self.lock();
        if state.name.as_deref() != Some(name) {
            state.name = Some(name.to_owned());
        }
        state.fraction = Some(fraction.clamp(0.0, 1.0));
    }

    /// Worker side: report the result (the last call).
    pub fn finish(&self, outcome: Outcome) {
        self.lock().outcome = Some(outcome);
    }

    /// App side: the file name and fraction done, if the worker has reported any.
    pub fn progress(&self) -> Option<(String, f64)> {
        let state = self.lock();
        Some((state.name.clone()?, state.fraction.unwrap_or(0.0)))
    }

    /// App side: take the outcome once the worker has finished.
    pub fn poll(&self) -> Option<Outcome> {
        self.lock().outcome.take()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BackgroundState> {
        // Plain assignments only: a poisoned lock still holds consistent data.
        self.shared.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// Parse in-memory bytes a slice per frame.
pub struct ChunkedLoad {
    name: String,
    bytes: Vec<u8>,
    offset: usize,
    parser: Parser,
}

impl ChunkedLoad {
    /// Start loading `bytes` shown to the user as `name`.
    pub fn new(name: String, bytes: Vec<u8>) -> Self {
        Self {
            name,
            bytes,
            offset: 0,
            parser: Parser::new(),
        }
    }

    /// The file name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Fraction of the bytes fed so far.
    pub fn fraction(&self) -> f64 {
        if self.bytes.is_empty() {
            1.0
        } else {
            self.offset as f64 / self.bytes.len() as f64
        }
    }

    /// Feed up to `max_bytes` more; returns the outcome once everything has been fed.
    pub fn step(&mut self, max_bytes: usize) -> Option<Outcome> {
        let rest = self.bytes.get(self.offset..).unwrap_or_default();
        let chunk = rest.get(..max_bytes.max(1)).unwrap_or(rest);
        self.parser.feed(chunk);
        self.offset += chunk.len();
        if self.offset < self.bytes.len() && !self.parser.gave_up() {
            return None;
        }
        let parser = std::mem::take(&mut self.parser);
        let name = std::mem::take(&mut self.name);
        Some(finish_outcome(parser, name))
    }

    /// Run to completion in one go (small inputs such as the embedded demo).
    pub fn run_to_end(mut self) -> Outcome {
        loop {
            if let Some(outcome) = self.step(usize::MAX) {
                return outcome;
            }
        }
    }
}

/// The incremental parser used by both paths: the core's [`StreamParser`] (gzip and format
/// detected from the content; input bytes are not kept beyond the current line).
pub struct Parser {
    inner: StreamParser,
    sniffer: SavedSessionSniffer,
    /// Recordings of device orientations (the live recorder's, for orientation-only devices),
    /// which core's parser refuses as not sensor data.
    orientations: Box<crate::live::OrientationCsvReader>,
    /// The raw bytes while the file may be orientation-only (a reference): dropped as soon as
    /// core's parser recognises sensor data, or beyond [`MAX_REFERENCE_BYTES`].
    kept: Option<Vec<u8>>,
}

/// Largest orientation-only file kept for reading as a reference (BROAD's longest truth file
/// is about 4 MB uncompressed).
pub const MAX_REFERENCE_BYTES: usize = 64 << 20;

impl Parser {
    /// A parser detecting everything from the content.
    pub fn new() -> Self {
        Self {
            inner: StreamParser::new(ParseOptions::default()),
            sniffer: SavedSessionSniffer::default(),
            orientations: Box::default(),
            kept: Some(Vec::new()),
        }
    }

    /// A parser for a file streamed to the end (`imulab fuse`, `imulab info`): the samples
    /// moved out by [`Parser::take_samples`] still count in the recording's analysis and in
    /// [`Parser::finish_summary`].
    pub fn streaming() -> Self {
        let mut parser = Self::new();
        parser.inner.analyse_taken_samples();
        parser
    }

    /// See [`StreamParser::skip_statistics`].
    pub fn skip_statistics(&mut self) {
        self.inner.skip_statistics();
    }

    /// The samples completed so far, moved out.
    pub fn take_samples(&mut self) -> Vec<imulab_core::formats::ImuSample> {
        self.inner.take_samples()
    }

    /// See [`StreamParser::settled_sensors`].
    pub fn settled_sensors(&self) -> Option<imulab_core::formats::Sensors> {
        self.inner.settled_sensors()
    }

    /// Feed the next chunk of the file.
    pub fn feed(&mut self, chunk: &[u8]) {
        self.sniffer.feed(chunk);
        self.orientations.feed(chunk);
        self.inner.feed(chunk);
        if self.gave_up() {
            self.kept = None;
        }
        if let Some(kept) = &mut self.kept {
            if self.inner.format().is_some() || kept.len() + chunk.len() > MAX_REFERENCE_BYTES {
                self.kept = None;
            } else {
                kept.extend_from_slice(chunk);
            }
        }
    }

    /// Whether the rest of the input cannot change the outcome: core's parser gave up on the
    /// content (binary data, UTF-16 text without a byte-order mark, a line too long before any
    /// data), which no orientation-only file is either. A file reader stops reading there.
    pub fn gave_up(&self) -> bool {
        use imulab_core::formats::ParseError;
        matches!(
            self.inner.detection_error(),
            Some(
                ParseError::Binary { .. }
                    | ParseError::Utf16 { .. }
                    | ParseError::LineTooLong { .. }
            )
        )
    }

    /// The file as reference rows, when core's parser did not find sensor data in it and
    /// [`imulab_core::formats::parse_reference`] reads it (quaternion columns).
    pub fn take_reference(&mut self) -> Option<Vec<imulab_core::formats::ReferenceSample>> {
        let kept = self.kept.take()?;
        if self.inner.format().is_some() {
            return None;
        }
        imulab_core::formats::parse_reference(&kept).ok()
    }

    /// The session line of an older session file, once the first line has been fed (see
    /// [`crate::saved_session`]).
    pub fn take_saved_session(
        &mut self,
    ) -> Option<Result<crate::saved_session::SavedSessionMeta, String>> {
        std::mem::take(&mut self.sniffer).finish()
    }

    /// Flush and assemble the recording; the error is one line for the user.
    pub fn finish(self) -> Result<Recording, String> {
        match self.inner.into_recording() {
            Ok(recording) => Ok(recording),
            Err(e) => self.orientations.finish().ok_or_else(|| e.to_string()),
        }
    }
}

impl Parser {
    /// [`Parser::finish`] and the summary `imulab info` prints, over every sample (those taken
    /// too, for a [`Parser::streaming`] parser).
    pub fn finish_summary(self) -> Result<(Recording, imulab_core::formats::Summary), String> {
        match self.inner.into_summary() {
            Ok(done) => Ok(done),
            Err(e) => match self.orientations.finish() {
                Some(recording) => {
                    let summary = recording.summary();
                    Ok((recording, summary))
                }
                None => Err(e.to_string()),
            },
        }
    }
}

impl Default for Parser {
    fn default() -> Self {
        Self::new()
    }
}

/// `outcome` with the sidecar beside `path` ([`crate::saved_session::sidecar_name`]) when it is
/// a recording without one and the sidecar exists: natively, opening `tumble.csv` reads
/// `tumble.csv.json` too. A sidecar that cannot be read comes as `Err` (the samples load). An
/// orientation-only file whose sidecar says it is a recording of device orientations becomes
/// that recording (see [`with_sidecar`]).
#[cfg(not(target_arch = "wasm32"))]
pub fn with_sidecar_beside(outcome: Outcome, path: &std::path::Path) -> Outcome {
    let wants_one = matches!(
        &outcome,
        Outcome::Recording { sidecar: None, .. }
            | Outcome::Reference {
                recording: Some(_),
                ..
            }
    );
    let Some(name) = path.file_name().filter(|_| wants_one) else {
        return outcome;
    };
    let beside = path.with_file_name(crate::saved_session::sidecar_name(&name.to_string_lossy()));
    if !beside.is_file() {
        return outcome;
    }
    let sidecar = std::fs::read(&beside)
        .map_err(|e| format!("cannot read {}: {e}", beside.display()))
        .and_then(|bytes| Sidecar::from_json(&bytes));
    with_sidecar(outcome, sidecar)
}

/// `outcome` with `sidecar`, the one that goes with it: given to a recording that has none; an
/// orientation-only file (a reference, or a recording of device orientations, see
/// [`Outcome::Reference`]) whose sidecar's kind is
/// [`SIDECAR_KIND_ORIENTATIONS`](crate::saved_session::SIDECAR_KIND_ORIENTATIONS) is that
/// recording. Otherwise `outcome` unchanged.
pub fn with_sidecar(outcome: Outcome, sidecar: Result<Sidecar, String>) -> Outcome {
    match outcome {
        Outcome::Recording {
            name,
            recording,
            sidecar: None,
        } => Outcome::Recording {
            name,
            recording,
            sidecar: Some(Box::new(sidecar)),
        },
        Outcome::Reference {
            name,
            recording: Some(recording),
            ..
        } if sidecar
            .as_ref()
            .is_ok_and(|s| s.kind == crate::saved_session::SIDECAR_KIND_ORIENTATIONS) =>
        {
            Outcome::Recording {
                name,
                recording,
                sidecar: Some(Box::new(sidecar)),
            }
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_only_files_come_out_as_references_and_recordings_do_not() {
        let truth = b"Time (s),W,X,Y,Z,Movement\n0,1,0,0,0,0\n0.01,NaN,NaN,NaN,NaN,1\n\
                      0.02,0.7071067811865476,0,0,0.7071067811865476,1\n";
        let gz = imulab_core::formats::write::gzip(truth);
        for bytes in [truth.to_vec(), gz] {
            match ChunkedLoad::new("t.truth.csv.gz".to_owned(), bytes).run_to_end() {
                Outcome::Reference {
                    rows, recording, ..
                } => {
                    assert_eq!(rows.len(), 3);
                    assert!(rows[1].earth_from_body.is_none());
                    // Not the live recorder's layout (a Movement column): no recording.
                    assert!(recording.is_none());
                }
                other => panic!("not a reference: {other:?}"),
            }
        }
        // The live recorder's orientation recording: both.
        let device = format!(
            "{}\n0,1,0,0,0\n0.1,1,0,0,0\n",
            crate::live::ORIENTATION_HEADER
        );
        assert!(matches!(
            ChunkedLoad::new("o.csv".to_owned(), device.into_bytes()).run_to_end(),
            Outcome::Reference {
                recording: Some(_),
                ..
            }
        ));
        // Sensor data: a recording, fed in small chunks (the kept bytes are dropped early).
        let out = imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
            duration_secs: 1.0,
            ..imulab_core::sim::SimConfig::default()
        })
        .expect("sim");
        let csv = imulab_core::formats::write::xio_csv_string(
            &out.samples,
            &imulab_core::formats::write::CsvWriteOptions::default(),
        );
        let mut load = ChunkedLoad::new("r.csv".to_owned(), csv.into_bytes());
        let outcome = loop {
            if let Some(o) = load.step(4096) {
                break o;
            }
            assert!(load.parser.kept.as_ref().is_none_or(|k| k.len() <= 4096));
        };
        assert!(matches!(outcome, Outcome::Recording { .. }));
    }
}
