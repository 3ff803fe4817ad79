//! Live recordings survive: a running live recording is written through to a journal as it grows, so
//! closing the window or the tab, a crash or an unplug loses at most the last flush interval;
//! on the next start the app offers to restore it.
//!
//! The journal's bytes are exactly the file the recorder saves ([`Recorder::to_bytes`]): the
//! x-io CSV header on line 1, then rows appended every [`FLUSH_INTERVAL_SECS`] of app time (or
//! a recording of device orientations, [`super::ORIENTATION_HEADER`] rows). So a journal
//! replays through the normal loader like any recording, and opens in any CSV reader. Beside
//! the bytes a store keeps a small [`JournalMeta`] (source, start time, samples, duration, the
//! latest calibration in force), written together with each append, which the restore prompt
//! shows and restore re-applies (the recording's sidecar's role).
//!
//! This module is the platform-independent logic; where the bytes go is a [`JournalStore`]:
//! natively a file in the app's data directory (`crate::platform::journal_store`), in the
//! browser `IndexedDB` through the page's small JS shim (`window.imulabJournal`, see
//! `web/index.html`), in tests [`MemoryStore`].

use std::cell::RefCell;
use std::rc::Rc;

use imulab_core::calibration::MagCalibration;
use imulab_core::formats::Sensors;
use imulab_core::formats::write::{sensors_present, xio_header};

use super::record::{ORIENTATION_HEADER, Recorder, orientation_rows, xio_rows};
use crate::saved_session::StoredCalibration;

/// The version written in [`JournalMeta::imulab_journal`].
pub const JOURNAL_VERSION: u32 = 1;

/// App time between two flushes of a running recording, seconds: the most a crash loses
/// (plus, in the browser, the one `IndexedDB` transaction in flight).
pub const FLUSH_INTERVAL_SECS: f64 = 0.25;

/// Label of the restore prompt's button that restores the journal.
pub const RESTORE_LABEL: &str = "Restore";
/// Label of the restore prompt's button that throws the journal away.
pub const DISCARD_LABEL: &str = "Discard";
/// Heading of the restore prompt.
pub const RESTORE_HEADING: &str = "Unfinished live recording";

/// What a store keeps beside the journal's bytes (JSON; the prompt shows it).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JournalMeta {
    /// Format version ([`JOURNAL_VERSION`]).
    pub imulab_journal: u32,
    /// The live source's name.
    pub source: String,
    /// Wall-clock time the recording started, milliseconds since the Unix epoch (UTC).
    pub started_unix_ms: f64,
    /// Wall-clock time of the latest flush, milliseconds since the Unix epoch.
    pub updated_unix_ms: f64,
    /// `"samples"` (x-io CSV) or `"orientations"` (device orientations).
    pub kind: String,
    /// Samples (or device orientations) in the journal.
    pub samples: usize,
    /// Time of the first journaled sample, seconds (the recording's own clock).
    pub first_time_secs: Option<f64>,
    /// Time of the last journaled sample, seconds.
    pub last_time_secs: Option<f64>,
    /// Bytes in the journal.
    pub bytes: u64,
    /// The magnetometer calibration in force at the latest flush (`None`: raw).
    pub calibration: Option<StoredCalibration>,
}

impl JournalMeta {
    /// A journal with nothing in it yet.
    pub fn new(source: &str, started_unix_ms: f64) -> Self {
        Self {
            imulab_journal: JOURNAL_VERSION,
            source: source.to_owned(),
            started_unix_ms,
            updated_unix_ms: started_unix_ms,
            kind: "samples".to_owned(),
            samples: 0,
            first_time_secs: None,
            last_time_secs: None,
            bytes: 0,
            calibration: None,
        }
    }

    /// Read a store's meta JSON.
    ///
    /// # Errors
    /// Malformed JSON, or a version newer than this build reads.
    pub fn from_json(json: &str) -> Result<Self, String> {
        let meta: Self = serde_json::from_str(json)
            .map_err(|e| format!("the journal's note is malformed: {e}"))?;
        if meta.imulab_journal > JOURNAL_VERSION {
            return Err(format!(
                "journal version {} is newer than this imulab reads ({JOURNAL_VERSION})",
                meta.imulab_journal
            ));
        }
        Ok(meta)
    }

    /// The meta as one line of JSON.
    pub fn to_json(&self) -> String {
        // Plain data: serde_json cannot fail on it; an empty object reads back as an error.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_owned())
    }

    /// Seconds between the first and the last journaled sample.
    pub fn duration_secs(&self) -> f64 {
        match (self.first_time_secs, self.last_time_secs) {
            (Some(a), Some(b)) if (b - a).is_finite() => (b - a).max(0.0),
            _ => 0.0,
        }
    }

    /// What the prompt says about the journal, a line per item, `now_unix_ms` the clock now.
    pub fn describe(&self, now_unix_ms: f64) -> Vec<String> {
        let what = if self.kind == "orientations" {
            "device orientations"
        } else {
            "samples"
        };
        let mut lines = vec![
            format!("From: {}", self.source),
            format!(
                "{} {what}, {:.1} s ({} bytes)",
                self.samples,
                self.duration_secs(),
                self.bytes
            ),
            format!(
                "Started {} ({}), last written {}",
                format_utc(self.started_unix_ms),
                format_ago(now_unix_ms - self.started_unix_ms),
                format_utc(self.updated_unix_ms)
            ),
        ];
        lines.push(match &self.calibration {
            Some(c) => format!(
                "Calibration in force: model {}, hard iron [{:.2} {:.2} {:.2}] µT (re-applied on \
                 restore)",
                c.model, c.hard_iron_ut[0], c.hard_iron_ut[1], c.hard_iron_ut[2]
            ),
            None => "Calibration in force: none".to_owned(),
        });
        lines
    }

    /// The name the restored recording is shown under.
    pub fn restored_name(&self) -> String {
        format!(
            "restored live recording ({}, {})",
            self.source,
            format_utc(self.started_unix_ms)
        )
    }
}

/// `2026-12-13 05:41:07 UTC` for milliseconds since the Unix epoch (`unknown time` when not
/// finite or before 1970).
pub fn format_utc(unix_ms: f64) -> String {
    if !unix_ms.is_finite() || !(0.0..=1e15).contains(&unix_ms) {
        return "unknown time".to_owned();
    }
    // In range (checked above): the cast is exact to the second.
    let secs = (unix_ms / 1000.0).floor() as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Year, month, day of a count of days since 1970-01-01 (Howard Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// `3 min ago`, `2 h ago`, `just now`.
fn format_ago(ms: f64) -> String {
    let secs = ms / 1000.0;
    if !secs.is_finite() || secs < 0.0 {
        "time unknown".to_owned()
    } else if secs < 60.0 {
        "just now".to_owned()
    } else if secs < 3600.0 {
        format!("{:.0} min ago", (secs / 60.0).floor())
    } else if secs < 172_800.0 {
        format!("{:.0} h ago", (secs / 3600.0).floor())
    } else {
        format!("{:.0} days ago", (secs / 86_400.0).floor())
    }
}

/// An unfinished journal left by an earlier run.
#[derive(Clone, Debug, PartialEq)]
pub enum Pending {
    /// The store is still looking (the browser's `IndexedDB` answers asynchronously).
    Checking,
    /// None.
    None,
    /// One, described by its meta.
    Found(Box<JournalMeta>),
}

/// Where a journal's bytes go (see the module docs). A store never blocks for long and never
/// panics; failures come back as a reason a user can read.
pub trait JournalStore {
    /// Replace whatever the store holds with a new journal: `meta` and its first bytes.
    ///
    /// # Errors
    /// The store cannot write.
    fn begin(&mut self, meta: &JournalMeta, bytes: &[u8]) -> Result<(), String>;

    /// Append `bytes` to the journal and replace its meta (together, where the store can).
    ///
    /// # Errors
    /// The store cannot write.
    fn append(&mut self, meta: &JournalMeta, bytes: &[u8]) -> Result<(), String>;

    /// Remove the journal (the recording was stopped and saved, or discarded).
    fn clear(&mut self);

    /// The unfinished journal of an earlier run, if any (polled until not `Checking`).
    fn pending(&mut self) -> Pending;

    /// Start reading the journal's bytes; [`Self::poll_load`] gives them.
    fn start_load(&mut self);

    /// The bytes [`Self::start_load`] asked for, once read (`None` while reading).
    fn poll_load(&mut self) -> Option<Result<Vec<u8>, String>>;

    /// The journal was restored into the app: remove it, or keep its file as a recording (the
    /// native store moves it beside itself and returns the path). Default: remove it.
    fn keep_restored(&mut self) -> Option<String> {
        self.clear();
        None
    }
}

/// Makes a store for each recording (and for the restore check); `None` when the platform has
/// none (a page without the JS shim, a home directory that cannot be found).
pub type JournalFactory = Rc<dyn Fn() -> Option<Box<dyn JournalStore>>>;

/// The bytes of a journal to load: up to and including its last line end (a line torn by a
/// crash in the middle of a write is left out).
pub fn journal_bytes(mut bytes: Vec<u8>) -> Vec<u8> {
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    bytes.truncate(end);
    bytes
}

/// Which layout the journal was begun with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Layout {
    /// x-io CSV with these columns.
    Samples(Sensors),
    /// Device orientations.
    Orientations,
}

/// The write-through journal of one running recording (see the module docs).
pub struct Journal {
    store: Box<dyn JournalStore>,
    meta: JournalMeta,
    /// `None` until the first write (and after a failed write: the next flush rewrites it).
    layout: Option<Layout>,
    /// Samples (or orientations) already in the store.
    written: usize,
    last_flush_secs: Option<f64>,
    error: Option<String>,
}

impl Journal {
    /// A journal of a recording of `source` that started at `started_unix_ms`; nothing is
    /// written until the recording has data.
    pub fn new(store: Box<dyn JournalStore>, source: &str, started_unix_ms: f64) -> Self {
        Self {
            store,
            meta: JournalMeta::new(source, started_unix_ms),
            layout: None,
            written: 0,
            last_flush_secs: None,
            error: None,
        }
    }

    /// Flush if [`FLUSH_INTERVAL_SECS`] of app time passed since the last flush (`now_secs`,
    /// the app's clock); returns whether it flushed.
    pub fn step(
        &mut self,
        recorder: &Recorder,
        calibration: Option<&MagCalibration>,
        now_secs: f64,
        now_unix_ms: f64,
    ) -> bool {
        if let Some(last) = self.last_flush_secs
            && now_secs >= last
            && now_secs - last < FLUSH_INTERVAL_SECS
        {
            return false;
        }
        self.last_flush_secs = Some(now_secs);
        self.flush(recorder, calibration, now_unix_ms);
        true
    }

    /// Write what the recorder has that the store has not, with the meta (a no-op while the
    /// recording is empty).
    pub fn flush(
        &mut self,
        recorder: &Recorder,
        calibration: Option<&MagCalibration>,
        now_unix_ms: f64,
    ) {
        if recorder.is_empty() {
            return;
        }
        let samples = recorder.samples();
        let orientations = recorder.orientations();
        let stored_cal = calibration.map(StoredCalibration::from);
        let unchanged = self.layout.is_some()
            && recorder.len() == self.written
            && stored_cal == self.meta.calibration;
        if unchanged {
            return;
        }
        self.meta.updated_unix_ms = now_unix_ms;
        self.meta.calibration = stored_cal;
        self.meta.samples = recorder.len();
        let times = if samples.is_empty() {
            (
                orientations.first().map(|o| o.time_secs),
                orientations.last().map(|o| o.time_secs),
            )
        } else {
            (
                samples.first().map(|s| s.time_secs),
                samples.last().map(|s| s.time_secs),
            )
        };
        (self.meta.first_time_secs, self.meta.last_time_secs) = times;

        // What to append to the layout written so far; `None`: (re)write the whole journal.
        let append: Option<String> = match self.layout {
            None => None,
            Some(Layout::Samples(columns)) => {
                let new = samples.get(self.written..).unwrap_or_default();
                let have = sensors_present(new);
                let fits = (!have.gyro || columns.gyro)
                    && (!have.accel || columns.accel)
                    && (!have.mag || columns.mag);
                fits.then(|| xio_rows(new, columns))
            }
            // Samples arrived after orientations: the recording is the samples now.
            Some(Layout::Orientations) => samples
                .is_empty()
                .then(|| orientation_rows(orientations.get(self.written..).unwrap_or_default())),
        };
        let result = if let Some(rows) = append {
            self.meta.bytes += rows.len() as u64;
            self.store.append(&self.meta, rows.as_bytes())
        } else {
            let (layout, bytes) = if samples.is_empty() {
                let mut text = ORIENTATION_HEADER.to_owned();
                text.push('\n');
                text.push_str(&orientation_rows(orientations));
                (Layout::Orientations, text)
            } else {
                let columns = sensors_present(samples);
                let mut text = xio_header(columns);
                text.push('\n');
                text.push_str(&xio_rows(samples, columns));
                (Layout::Samples(columns), text)
            };
            match layout {
                Layout::Samples(_) => "samples",
                Layout::Orientations => "orientations",
            }
            .clone_into(&mut self.meta.kind);
            self.meta.bytes = bytes.len() as u64;
            self.layout = Some(layout);
            self.store.begin(&self.meta, bytes.as_bytes())
        };
        match result {
            Ok(()) => {
                self.written = recorder.len();
                self.error = None;
            }
            Err(e) => {
                // The store may hold part of it: the next flush rewrites the whole journal.
                log::warn!("live recording journal: {e}");
                self.layout = None;
                self.written = 0;
                self.error = Some(e);
            }
        }
    }

    /// The recording was stopped (and saved): remove the journal.
    pub fn finish(mut self) {
        self.store.clear();
    }

    /// Samples (or orientations) in the store.
    pub fn written(&self) -> usize {
        if self.layout.is_some() {
            self.written
        } else {
            0
        }
    }

    /// The meta as last written.
    pub fn meta(&self) -> &JournalMeta {
        &self.meta
    }

    /// Why the last write failed, if it did.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

/// What a [`MemoryStore`] holds.
#[derive(Debug, Default)]
pub struct MemoryJournal {
    /// The journal's bytes (`None`: no journal).
    pub bytes: Option<Vec<u8>>,
    /// The meta last written.
    pub meta: Option<JournalMeta>,
    /// Writes so far (begin + append).
    pub writes: usize,
    /// Make the next writes fail with this reason (tests of a full disk).
    pub fail_with: Option<String>,
    loaded: Option<Vec<u8>>,
}

/// A store in memory, shared between clones (tests; a platform without storage could use it).
#[derive(Clone, Debug, Default)]
pub struct MemoryStore {
    /// The shared contents.
    pub inner: Rc<RefCell<MemoryJournal>>,
}

impl JournalStore for MemoryStore {
    fn begin(&mut self, meta: &JournalMeta, bytes: &[u8]) -> Result<(), String> {
        let mut j = self.inner.borrow_mut();
        if let Some(e) = &j.fail_with {
            return Err(e.clone());
        }
        j.bytes = Some(bytes.to_vec());
        j.meta = Some(meta.clone());
        j.writes += 1;
        Ok(())
    }

    fn append(&mut self, meta: &JournalMeta, bytes: &[u8]) -> Result<(), String> {
        let mut j = self.inner.borrow_mut();
        if let Some(e) = &j.fail_with {
            return Err(e.clone());
        }
        j.bytes
            .get_or_insert_with(Vec::new)
            .extend_from_slice(bytes);
        j.meta = Some(meta.clone());
        j.writes += 1;
        Ok(())
    }

    fn clear(&mut self) {
        let mut j = self.inner.borrow_mut();
        j.bytes = None;
        j.meta = None;
    }

    fn pending(&mut self) -> Pending {
        let j = self.inner.borrow();
        match (&j.bytes, &j.meta) {
            (Some(_), Some(meta)) => Pending::Found(Box::new(meta.clone())),
            _ => Pending::None,
        }
    }

    fn start_load(&mut self) {
        let j = &mut *self.inner.borrow_mut();
        j.loaded.clone_from(&j.bytes);
    }

    fn poll_load(&mut self) -> Option<Result<Vec<u8>, String>> {
        Some(
            self.inner
                .borrow_mut()
                .loaded
                .take()
                .ok_or_else(|| "the journal is gone".to_owned()),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::recording_bytes;
    use imulab_core::formats::{
        DeviceOrientation, FormatKind, ImuSample, OrientationSource, ParseOptions, parse_bytes,
    };
    use nalgebra::{UnitQuaternion, Vector3};

    fn sim_samples(secs: f64) -> Vec<ImuSample> {
        imulab_core::sim::simulate(&imulab_core::sim::SimConfig {
            duration_secs: secs,
            hard_iron_ut: Vector3::new(10.0, -5.0, 3.0),
            ..imulab_core::sim::SimConfig::default()
        })
        .expect("sim")
        .samples
    }

    /// Feed `samples` to a recorder in chunks, flushing after each; the store's bytes.
    fn journal_in_chunks(
        samples: &[ImuSample],
        chunk: usize,
        calibration: Option<&MagCalibration>,
    ) -> (MemoryStore, Journal) {
        let store = MemoryStore::default();
        let mut journal = Journal::new(Box::new(store.clone()), "Simulated device", 1.0e12);
        let mut rec = Recorder::new();
        let mut t = 0.0;
        for part in samples.chunks(chunk) {
            assert!(rec.extend(part));
            t += 1.0;
            assert!(journal.step(&rec, calibration, t, 1.0e12 + t * 1000.0));
        }
        (store, journal)
    }

    #[test]
    fn the_journal_is_byte_for_byte_the_saved_recording_in_any_chunking() {
        let samples = sim_samples(3.0);
        let cal = MagCalibration::identity(49.0);
        let whole = recording_bytes(&samples);
        for chunk in [1, 7, 100, samples.len()] {
            let (store, journal) = journal_in_chunks(&samples, chunk, Some(&cal));
            let inner = store.inner.borrow();
            assert_eq!(
                inner.bytes.as_deref(),
                Some(whole.as_slice()),
                "chunks of {chunk}"
            );
            let meta = inner.meta.as_ref().expect("meta");
            assert_eq!(meta.samples, samples.len());
            assert_eq!(meta.bytes, whole.len() as u64);
            assert_eq!(journal.written(), samples.len());
            assert_eq!(meta.calibration, Some(StoredCalibration::from(&cal)));
            let span = samples.last().expect("s").time_secs - samples[0].time_secs;
            assert!((meta.duration_secs() - span).abs() < 1e-12);
        }
        // And it parses back as the recording.
        let back = parse_bytes(&whole, &ParseOptions::default()).expect("parse");
        assert_eq!(back.format, FormatKind::XioCsv);
        assert_eq!(back.samples.len(), samples.len());
        assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    }

    #[test]
    fn flushes_wait_for_the_interval_and_skip_when_nothing_changed() {
        let samples = sim_samples(1.0);
        let store = MemoryStore::default();
        let mut journal = Journal::new(Box::new(store.clone()), "src", 0.0);
        let mut rec = Recorder::new();
        // Nothing recorded: nothing written.
        assert!(journal.step(&rec, None, 0.0, 0.0));
        assert_eq!(store.inner.borrow().writes, 0);
        assert!(store.inner.borrow().bytes.is_none());
        rec.extend(&samples[..10]);
        // Within the interval of the last flush: no flush.
        assert!(!journal.step(&rec, None, 0.2, 0.0));
        assert!(journal.step(&rec, None, 0.5, 0.0));
        assert_eq!(store.inner.borrow().writes, 1);
        // Nothing new: no write.
        assert!(journal.step(&rec, None, 1.0, 0.0));
        assert_eq!(store.inner.borrow().writes, 1);
        // A new calibration alone: the meta is rewritten (an empty append).
        let cal = MagCalibration::identity(50.0);
        assert!(journal.step(&rec, Some(&cal), 1.5, 0.0));
        assert_eq!(store.inner.borrow().writes, 2);
        assert!(
            store
                .inner
                .borrow()
                .meta
                .as_ref()
                .expect("m")
                .calibration
                .is_some()
        );
        // A clock that went backwards flushes rather than waiting forever.
        rec.extend(&samples[10..20]);
        assert!(journal.step(&rec, Some(&cal), 0.1, 0.0));
        assert_eq!(store.inner.borrow().meta.as_ref().expect("m").samples, 20);
    }

    #[test]
    fn a_new_sensor_rewrites_the_journal_with_its_columns() {
        let samples = sim_samples(1.0);
        let mut no_mag: Vec<ImuSample> = samples[..30].to_vec();
        for s in &mut no_mag {
            s.mag_ut = None;
        }
        let mut all = no_mag.clone();
        all.extend_from_slice(&samples[30..60]);
        let store = MemoryStore::default();
        let mut journal = Journal::new(Box::new(store.clone()), "src", 0.0);
        let mut rec = Recorder::new();
        rec.extend(&no_mag);
        journal.flush(&rec, None, 0.0);
        let header = |store: &MemoryStore| {
            String::from_utf8_lossy(store.inner.borrow().bytes.as_deref().expect("b"))
                .lines()
                .next()
                .map(str::to_owned)
                .expect("header")
        };
        assert!(
            !header(&store).contains("Magnetometer"),
            "{}",
            header(&store)
        );
        rec.extend(&samples[30..60]);
        journal.flush(&rec, None, 0.0);
        let bytes = store.inner.borrow().bytes.clone().expect("b");
        assert_eq!(bytes, recording_bytes(&all));
        let back = parse_bytes(&bytes, &ParseOptions::default()).expect("parse");
        assert_eq!(back.samples.len(), 60);
        assert!(back.samples[59].mag_ut.is_some() && back.samples[0].mag_ut.is_none());
    }

    #[test]
    fn device_orientations_are_journaled_in_their_layout() {
        let orientations: Vec<DeviceOrientation> = (0..50)
            .map(|i| DeviceOrientation {
                time_secs: f64::from(i) * 0.01,
                earth_from_body: UnitQuaternion::from_euler_angles(0.1, 0.2, f64::from(i) * 0.02),
                source: OrientationSource::AdafruitQuaternion,
            })
            .collect();
        let store = MemoryStore::default();
        let mut journal = Journal::new(Box::new(store.clone()), "AHRS", 0.0);
        let mut rec = Recorder::new();
        rec.extend_orientations(&orientations[..20]);
        journal.flush(&rec, None, 0.0);
        rec.extend_orientations(&orientations[20..]);
        journal.flush(&rec, None, 0.0);
        let inner = store.inner.borrow();
        assert_eq!(inner.bytes.as_deref(), Some(rec.to_bytes().as_slice()));
        assert_eq!(inner.meta.as_ref().expect("m").kind, "orientations");
        let mut reader = crate::live::OrientationCsvReader::new();
        reader.feed(inner.bytes.as_deref().expect("b"));
        assert_eq!(reader.finish().expect("recording").orientations.len(), 50);
    }

    #[test]
    fn a_failed_write_is_reported_and_the_next_flush_rewrites_everything() {
        let samples = sim_samples(1.0);
        let store = MemoryStore::default();
        let mut journal = Journal::new(Box::new(store.clone()), "src", 0.0);
        let mut rec = Recorder::new();
        rec.extend(&samples[..10]);
        journal.flush(&rec, None, 0.0);
        store.inner.borrow_mut().fail_with = Some("disk full".to_owned());
        rec.extend(&samples[10..20]);
        journal.flush(&rec, None, 0.0);
        assert_eq!(journal.error(), Some("disk full"));
        assert_eq!(journal.written(), 0);
        store.inner.borrow_mut().fail_with = None;
        rec.extend(&samples[20..30]);
        journal.flush(&rec, None, 0.0);
        assert_eq!(journal.error(), None);
        assert_eq!(
            store.inner.borrow().bytes.as_deref(),
            Some(recording_bytes(&samples[..30]).as_slice())
        );
    }

    #[test]
    fn finishing_removes_the_journal_and_a_torn_line_is_left_out_on_load() {
        let samples = sim_samples(1.0);
        let (store, journal) = journal_in_chunks(&samples, 25, None);
        let mut reader_store = store.clone();
        let Pending::Found(meta) = reader_store.pending() else {
            panic!("no pending journal");
        };
        assert_eq!(meta.samples, samples.len());
        // A crash in the middle of a line: the torn row is dropped, the rest loads.
        let mut bytes = store.inner.borrow().bytes.clone().expect("b");
        bytes.extend_from_slice(b"12.5,0.1,0.");
        let back = parse_bytes(&journal_bytes(bytes), &ParseOptions::default()).expect("parse");
        assert_eq!(back.samples.len(), samples.len());
        assert!(back.warnings.is_empty(), "{:?}", back.warnings);
        journal.finish();
        assert_eq!(reader_store.pending(), Pending::None);
    }

    #[test]
    fn meta_round_trips_and_describes_itself() {
        let mut meta = JournalMeta::new(
            "Simulated device (100 Hz, MotionCal Raw:)",
            1_765_604_467_000.0,
        );
        meta.samples = 1234;
        meta.first_time_secs = Some(1.0);
        meta.last_time_secs = Some(13.34);
        meta.updated_unix_ms = meta.started_unix_ms + 12_340.0;
        let back = JournalMeta::from_json(&meta.to_json()).expect("json");
        assert_eq!(back, meta);
        let lines = meta.describe(meta.started_unix_ms + 5.0 * 60_000.0);
        let text = lines.join("\n");
        assert!(text.contains("Simulated device"), "{text}");
        assert!(text.contains("1234 samples, 12.3 s"), "{text}");
        // 1765604467 s is 2025-12-13 05:41:07 UTC.
        assert!(text.contains("2025-12-13 05:41:07 UTC"), "{text}");
        assert!(text.contains("5 min ago"), "{text}");
        let mut newer = meta;
        newer.imulab_journal = JOURNAL_VERSION + 1;
        assert!(JournalMeta::from_json(&newer.to_json()).is_err());
        assert!(JournalMeta::from_json("{").is_err());
    }

    #[test]
    fn dates_match_known_instants() {
        assert_eq!(format_utc(0.0), "1970-01-01 00:00:00 UTC");
        // 951782400 s: 2000-02-29 00:00:00 (a leap day of a century leap year).
        assert_eq!(format_utc(951_782_400_000.0), "2000-02-29 00:00:00 UTC");
        // 4107542399 s: 2100-02-28 23:59:59 (2100 is no leap year).
        assert_eq!(format_utc(4_107_542_399_000.0), "2100-02-28 23:59:59 UTC");
        assert_eq!(format_utc(f64::NAN), "unknown time");
        assert_eq!(format_utc(-1.0), "unknown time");
    }
}
