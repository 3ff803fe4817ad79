//! Native (desktop) platform code: file dialogs, reading files, background threads.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::loader::{Background, Outcome, Parser, READ_CHUNK_BYTES};

/// File-name filters for recordings in the open dialog.
const RECORDING_EXTENSIONS: &[&str] = &["csv", "gz", "txt", "log", "tsv"];

/// Install the fonts: egui's defaults (Ubuntu-Light, Hack for monospace, egui's icons), which
/// the `default_fonts` feature of the native build provides; nothing to do.
pub fn install_fonts(_ctx: &egui::Context) {}

/// Whether a desktop file chooser can be reached. rfd's `xdg-portal` backend asks
/// xdg-desktop-portal over the session D-Bus; with no session bus (a bare X server, a minimal
/// window manager) it returns "no file" at once, which would look like a dialog that never
/// opened.
fn file_chooser_available() -> bool {
    session_bus_reachable(
        std::env::var_os("DBUS_SESSION_BUS_ADDRESS").as_deref(),
        std::env::var_os("XDG_RUNTIME_DIR").as_deref(),
    )
}

/// A session bus is named by `DBUS_SESSION_BUS_ADDRESS`, or sits at its default place,
/// `$XDG_RUNTIME_DIR/bus`.
fn session_bus_reachable(
    bus_address: Option<&std::ffi::OsStr>,
    runtime_dir: Option<&std::ffi::OsStr>,
) -> bool {
    bus_address.is_some_and(|a| !a.is_empty())
        || runtime_dir.is_some_and(|d| Path::new(d).join("bus").exists())
}

/// What the user is told when no file chooser can open.
fn no_file_chooser() -> Outcome {
    Outcome::Failed {
        name: None,
        message: "no file chooser is available on this desktop (it needs xdg-desktop-portal on \
                  the session D-Bus): drag the file onto the window, or start imulab with \
                  `imulab open FILE`"
            .to_owned(),
    }
}

/// "Open…": show the file dialog and read + parse the chosen file on a background thread.
/// The returned handle reports progress and a parsed [`Outcome::Recording`].
pub fn open_recording(ctx: &egui::Context) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    spawn("imulab-open", move || {
        if !file_chooser_available() {
            worker.finish(no_file_chooser());
            ctx.request_repaint();
            return;
        }
        let picked = rfd::FileDialog::new()
            .set_title("Open a recording")
            .add_filter("Recordings", RECORDING_EXTENSIONS)
            .add_filter("All files", &["*"])
            .pick_file();
        match picked {
            Some(path) => load_file(&path, &worker, &ctx),
            None => worker.finish(Outcome::Cancelled),
        }
        ctx.request_repaint();
    })
    .map(|()| background)
}

/// A file dropped on the window: read + parse it from its path on a background thread (or take
/// its bytes when the integration has no path for it).
pub fn load_dropped(file: egui::DroppedFileHandle, ctx: &egui::Context) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    spawn("imulab-load", move || {
        let path: PathBuf = file.path().to_path_buf();
        if path.is_file() {
            load_file(&path, &worker, &ctx);
        } else {
            let name = file_name(&path);
            worker.finish(match file.bytes() {
                Ok(bytes) => Outcome::Bytes { name, bytes },
                Err(message) => Outcome::Failed {
                    name: Some(name),
                    message,
                },
            });
        }
        ctx.request_repaint();
    })
    .map(|()| background)
}

/// Read + parse a recording from a path on a background thread (`imulab open FILE`).
pub fn load_path(path: PathBuf, ctx: &egui::Context) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    spawn("imulab-load", move || {
        load_file(&path, &worker, &ctx);
        ctx.request_repaint();
    })
    .map(|()| background)
}

/// "Open model…": pick an OBJ file; its bytes arrive as [`Outcome::Bytes`].
pub fn pick_model_file(ctx: &egui::Context) -> Option<Background> {
    pick_bytes(ctx, "Open a device model", "Wavefront OBJ", &["obj"])
}

/// "Load reference…": pick a reference orientation file (BROAD's truth, an orientation CSV);
/// its bytes arrive as [`Outcome::Bytes`] (such files are a few MB: read whole).
pub fn pick_reference_file(ctx: &egui::Context) -> Option<Background> {
    pick_bytes(
        ctx,
        "Load a reference orientation",
        "Orientation CSV",
        RECORDING_EXTENSIONS,
    )
}

fn pick_bytes(
    ctx: &egui::Context,
    title: &'static str,
    filter: &'static str,
    extensions: &'static [&'static str],
) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    spawn("imulab-pick", move || {
        if !file_chooser_available() {
            worker.finish(no_file_chooser());
            ctx.request_repaint();
            return;
        }
        let picked = rfd::FileDialog::new()
            .set_title(title)
            .add_filter(filter, extensions)
            .add_filter("All files", &["*"])
            .pick_file();
        let outcome = match picked {
            None => Outcome::Cancelled,
            Some(path) => {
                let name = file_name(&path);
                match std::fs::read(&path) {
                    Ok(bytes) => Outcome::Bytes { name, bytes },
                    Err(e) => Outcome::Failed {
                        name: Some(name),
                        message: format!("cannot read {}: {e}", path.display()),
                    },
                }
            }
        };
        worker.finish(outcome);
        ctx.request_repaint();
    })
    .map(|()| background)
}

/// The last path component, for display.
pub fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Read `path` in chunks into the incremental parser, reporting progress; the last report is
/// the parsed recording or a one-line error.
fn load_file(path: &Path, worker: &Background, ctx: &egui::Context) {
    let name = file_name(path);
    worker.report_progress(&name, 0.0);
    let outcome = match read_into_parser(path, |fraction| {
        worker.report_progress(&name, fraction);
        ctx.request_repaint();
    }) {
        Ok(parser) => {
            crate::loader::with_sidecar_beside(crate::loader::finish_outcome(parser, name), path)
        }
        Err(message) => Outcome::Failed {
            name: Some(name),
            message,
        },
    };
    worker.finish(outcome);
}

/// Read a file in [`READ_CHUNK_BYTES`] chunks, feeding the parser (memory stays bounded by the
/// parsed samples, the file is never held whole). `progress` gets the fraction read.
pub fn read_and_parse(
    path: &Path,
    progress: impl FnMut(f64),
) -> Result<imulab_core::formats::Recording, String> {
    read_and_parse_saved_session(path, progress).map(|(recording, _)| recording)
}

/// [`read_and_parse`], also returning the session line of a session file.
pub fn read_and_parse_saved_session(
    path: &Path,
    progress: impl FnMut(f64),
) -> Result<
    (
        imulab_core::formats::Recording,
        Option<Result<crate::saved_session::SavedSessionMeta, String>>,
    ),
    String,
> {
    let mut parser = read_into_parser(path, progress)?;
    let saved_session = parser.take_saved_session();
    parser.finish().map(|recording| (recording, saved_session))
}

/// Feed the file at `path` to a [`Parser`] in [`READ_CHUNK_BYTES`] chunks.
fn read_into_parser(path: &Path, mut progress: impl FnMut(f64)) -> Result<Parser, String> {
    let mut file =
        std::fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let total = file.metadata().map_or(0, |m| m.len());
    let mut parser = Parser::new();
    let mut chunk = vec![0_u8; READ_CHUNK_BYTES];
    let mut read_total: u64 = 0;
    loop {
        let n = file
            .read(&mut chunk)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if n == 0 {
            break;
        }
        parser.feed(&chunk[..n]);
        read_total += n as u64;
        if parser.gave_up() {
            break;
        }
        if total > 0 {
            progress(read_total as f64 / total as f64);
        }
    }
    Ok(parser)
}

/// "Save…": ask where to save `bytes` (suggesting `file_name`) and write them, on a
/// background thread. The handle reports where the file went ([`Outcome::Saved`]) or why it
/// was not saved ([`Outcome::Failed`]).
pub fn save_file(ctx: &egui::Context, file_name: &str, bytes: Vec<u8>) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    let name = file_name.to_owned();
    let file_name = file_name.to_owned();
    let started = spawn("imulab-save", move || {
        if !file_chooser_available() {
            let message = "no file chooser is available on this desktop (it needs \
                           xdg-desktop-portal on the session D-Bus); the command line writes \
                           the same files (`imulab calibrate` and `imulab calibrate-imu` with \
                           `--export FORMAT --out PATH`, `imulab record --out PATH`)"
                .to_owned();
            super::report_save(super::SaveReport::Failed {
                name: file_name.clone(),
                message: message.clone(),
            });
            worker.finish(Outcome::Failed {
                name: Some(file_name),
                message,
            });
            ctx.request_repaint();
            return;
        }
        let picked = rfd::FileDialog::new()
            .set_title("Save")
            .set_file_name(&file_name)
            .save_file();
        let outcome = if let Some(path) = picked {
            match std::fs::write(&path, &bytes) {
                Ok(()) => {
                    let shown = path.display().to_string();
                    super::report_save(super::SaveReport::Written {
                        name: file_name.clone(),
                        path: shown.clone(),
                    });
                    Outcome::Saved {
                        name: file_name,
                        message: format!("saved to {shown}"),
                    }
                }
                Err(e) => {
                    let message = format!("{}: {e}", path.display());
                    super::report_save(super::SaveReport::Failed {
                        name: file_name.clone(),
                        message: message.clone(),
                    });
                    Outcome::Failed {
                        name: Some(file_name),
                        message,
                    }
                }
            }
        } else {
            super::report_save(super::SaveReport::Cancelled { name: file_name });
            Outcome::Cancelled
        };
        worker.finish(outcome);
        ctx.request_repaint();
    });
    if started.is_none() {
        super::report_save(super::SaveReport::Failed {
            name,
            message: "the save could not start (no thread)".to_owned(),
        });
    }
    started.map(|()| background)
}

/// "Save…" of a CSV file imulab wrote (a live recording, a saved session): ask where, then
/// write the CSV there and its sidecar beside it
/// ([`sidecar_name`](crate::saved_session::sidecar_name)), on a background thread. The handle
/// reports [`Outcome::Saved`] with both paths, or [`Outcome::Failed`].
pub fn save_with_sidecar(
    ctx: &egui::Context,
    files: crate::saved_session::CsvWithSidecar,
) -> Option<Background> {
    let background = Background::default();
    let worker = background.clone();
    let ctx = ctx.clone();
    spawn("imulab-save", move || {
        let name = files.file_name.clone();
        let outcome = if file_chooser_available() {
            rfd::FileDialog::new()
                .set_title("Save")
                .set_file_name(&name)
                .save_file()
                .map_or(Outcome::Cancelled, |path| write_with_sidecar(&path, &files))
        } else {
            Outcome::Failed {
                name: Some(name),
                message: "no file chooser is available on this desktop (it needs \
                          xdg-desktop-portal on the session D-Bus); `imulab record` writes a \
                          recording from the command line"
                    .to_owned(),
            }
        };
        worker.finish(outcome);
        ctx.request_repaint();
    })
    .map(|()| background)
}

/// Write `files` to `path` and its sidecar beside it.
pub fn write_with_sidecar(path: &Path, files: &crate::saved_session::CsvWithSidecar) -> Outcome {
    let saved_as = file_name(path);
    let beside = path.with_file_name(crate::saved_session::sidecar_name(&saved_as));
    let written = std::fs::write(path, &files.csv)
        .map_err(|e| format!("{}: {e}", path.display()))
        .and_then(|()| {
            std::fs::write(&beside, files.sidecar_json(&saved_as))
                .map_err(|e| format!("{} (the CSV was saved): {e}", beside.display()))
        });
    match written {
        Ok(()) => Outcome::Saved {
            name: saved_as,
            message: format!(
                "saved to {}, its sidecar {} beside it",
                path.display(),
                file_name(&beside)
            ),
        },
        Err(message) => Outcome::Failed {
            name: Some(saved_as),
            message,
        },
    }
}

/// Milliseconds since the Unix epoch (UTC), for the journal's times (0 if the clock is before
/// 1970).
pub fn unix_time_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1000.0)
}

/// Today's date (UTC) from the system clock, `(year, month, day)` (1970-01-01 if the clock is
/// before 1970).
pub fn today_utc() -> (i32, u32, u32) {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    imulab_core::geomag::civil_from_unix_days(i64::try_from(secs / 86_400).unwrap_or(0))
}

/// Whether the platform can locate the device: natively the place is typed.
pub fn geolocation_supported() -> bool {
    false
}

/// Ask for the device's position: natively there is no position service to ask.
pub fn request_geolocation(_ctx: &egui::Context) -> Result<(), String> {
    Err("no position service natively: type the latitude and longitude".to_owned())
}

/// The answer to the last [`request_geolocation`], once: natively never one.
pub fn take_geolocation() -> Option<Result<crate::field::GeoFix, String>> {
    None
}

/// The calibration the app would hand to the browser's panic download; natively nothing to do
/// (a panic ends the process; the journal file has the recording and its calibration).
pub fn note_calibration(_json: Option<&str>) {}

/// The directory live-recording journals go to: `$IMULAB_JOURNAL_DIR` if set, else
/// `journal/` in eframe's data directory for the app (where it keeps its settings file:
/// `~/.local/share/imulab/journal` on Linux, `~/Library/Application Support/imulab/journal`
/// on macOS, `%APPDATA%\imulab\data\journal` on Windows).
pub fn journal_dir() -> Option<PathBuf> {
    match std::env::var_os("IMULAB_JOURNAL_DIR") {
        Some(dir) if !dir.is_empty() => Some(PathBuf::from(dir)),
        _ => eframe::storage_dir("imulab").map(|d| d.join("journal")),
    }
}

/// The platform's journal store ([`FileJournal`] in [`journal_dir`]), `None` without a data
/// directory.
pub fn journal_store() -> Option<Box<dyn crate::live::journal::JournalStore>> {
    journal_dir().map(|dir| Box::new(FileJournal::new(dir)) as Box<_>)
}

/// The native journal store: `live-journal.csv` (the recording's bytes, appended) and
/// `live-journal.json` (its [`JournalMeta`](crate::live::journal::JournalMeta), replaced
/// atomically through a temporary file and a rename) in one directory. Each append is one
/// `write` to the file, which the OS has as soon as it returns: a crash or kill of imulab loses
/// nothing written (a power cut may lose what the OS had not yet put on disk).
pub struct FileJournal {
    dir: PathBuf,
    file: Option<std::fs::File>,
    loaded: Option<Result<Vec<u8>, String>>,
}

/// Name of the journal's bytes in its directory.
pub const JOURNAL_FILE: &str = "live-journal.csv";
/// Name of the journal's meta in its directory.
pub const JOURNAL_META_FILE: &str = "live-journal.json";

impl FileJournal {
    /// A store in `dir` (created on the first write).
    pub fn new(dir: PathBuf) -> Self {
        Self {
            dir,
            file: None,
            loaded: None,
        }
    }

    fn csv(&self) -> PathBuf {
        self.dir.join(JOURNAL_FILE)
    }

    fn write_meta(&self, meta: &crate::live::journal::JournalMeta) -> Result<(), String> {
        let tmp = self.dir.join(format!("{JOURNAL_META_FILE}.tmp"));
        std::fs::write(&tmp, meta.to_json())
            .and_then(|()| std::fs::rename(&tmp, self.dir.join(JOURNAL_META_FILE)))
            .map_err(|e| format!("cannot write {}: {e}", tmp.display()))
    }
}

impl crate::live::journal::JournalStore for FileJournal {
    fn begin(
        &mut self,
        meta: &crate::live::journal::JournalMeta,
        bytes: &[u8],
    ) -> Result<(), String> {
        use std::io::Write as _;
        self.file = None;
        std::fs::create_dir_all(&self.dir)
            .map_err(|e| format!("cannot create {}: {e}", self.dir.display()))?;
        let path = self.csv();
        let mut file = std::fs::File::create(&path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        file.write_all(bytes)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        self.write_meta(meta)?;
        self.file = Some(file);
        Ok(())
    }

    fn append(
        &mut self,
        meta: &crate::live::journal::JournalMeta,
        bytes: &[u8],
    ) -> Result<(), String> {
        use std::io::Write as _;
        let path = self.csv();
        let Some(file) = &mut self.file else {
            return Err(format!("{} is not open", path.display()));
        };
        if !bytes.is_empty() {
            file.write_all(bytes)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        self.write_meta(meta)
    }

    fn clear(&mut self) {
        self.file = None;
        for name in [JOURNAL_FILE, JOURNAL_META_FILE] {
            let _ = std::fs::remove_file(self.dir.join(name));
        }
    }

    fn pending(&mut self) -> crate::live::journal::Pending {
        use crate::live::journal::{JournalMeta, Pending};
        let Ok(info) = std::fs::metadata(self.csv()) else {
            return Pending::None;
        };
        let meta = std::fs::read_to_string(self.dir.join(JOURNAL_META_FILE))
            .map_err(|e| e.to_string())
            .and_then(|json| JournalMeta::from_json(&json));
        Pending::Found(Box::new(meta.unwrap_or_else(|e| {
            log::warn!("live recording journal: {e}");
            // The bytes without their note: say what is known.
            let modified_ms = info
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(f64::NAN, |d| d.as_secs_f64() * 1000.0);
            let mut meta = JournalMeta::new("unknown source", modified_ms);
            meta.bytes = info.len();
            meta
        })))
    }

    fn start_load(&mut self) {
        let path = self.csv();
        self.loaded =
            Some(std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display())));
    }

    fn poll_load(&mut self) -> Option<Result<Vec<u8>, String>> {
        self.loaded.take()
    }

    /// The restored journal is kept as a recording: moved to `imulab-restored-<start>.csv`
    /// beside it.
    fn keep_restored(&mut self) -> Option<String> {
        use crate::live::journal::Pending;
        let started = match self.pending() {
            Pending::Found(meta) => meta.started_unix_ms,
            Pending::None | Pending::Checking => return None,
        };
        let stamp: String = crate::live::journal::format_utc(started)
            .chars()
            .filter(char::is_ascii_digit)
            .collect();
        let target = self.dir.join(format!("imulab-restored-{stamp}.csv"));
        self.file = None;
        match std::fs::rename(self.csv(), &target) {
            Ok(()) => {
                let _ = std::fs::remove_file(self.dir.join(JOURNAL_META_FILE));
                Some(target.display().to_string())
            }
            Err(e) => {
                log::warn!("cannot keep the restored journal: {e}");
                self.clear();
                None
            }
        }
    }
}

fn spawn(name: &str, work: impl FnOnce() + Send + 'static) -> Option<()> {
    match std::thread::Builder::new()
        .name(name.to_owned())
        .spawn(work)
    {
        Ok(_) => Some(()),
        Err(e) => {
            log::error!("cannot start a thread: {e}");
            None
        }
    }
}

/// The demo recording's bytes (see [`crate::demo::bytes`]).
pub fn demo_bytes() -> Vec<u8> {
    crate::demo::DEMO_BYTES.to_vec()
}

#[cfg(test)]
mod file_chooser_tests {
    use super::session_bus_reachable;
    use std::ffi::OsStr;

    #[test]
    fn a_bus_address_or_the_default_socket_makes_the_chooser_available() {
        assert!(session_bus_reachable(
            Some(OsStr::new("unix:path=/run/user/1000/bus")),
            None
        ));
        assert!(!session_bus_reachable(None, None));
        assert!(!session_bus_reachable(Some(OsStr::new("")), None));
        // A runtime dir without a bus socket.
        let dir = std::env::temp_dir().join(format!("imulab-no-bus-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        assert!(!session_bus_reachable(None, Some(dir.as_os_str())));
        std::fs::write(dir.join("bus"), b"").expect("stand-in socket");
        assert!(session_bus_reachable(None, Some(dir.as_os_str())));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
