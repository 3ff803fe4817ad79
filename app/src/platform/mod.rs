//! Platform code: one module per target, same function signatures on both sides.

#[cfg(not(target_arch = "wasm32"))]
mod native;
#[cfg(not(target_arch = "wasm32"))]
pub use native::*;

#[cfg(target_arch = "wasm32")]
mod web;
#[cfg(target_arch = "wasm32")]
pub use web::*;

/// What became of a file save, for the panel that asked for it to say where the file went.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SaveReport {
    /// Written natively to `path`.
    Written {
        /// The suggested file name.
        name: String,
        /// Where it was written.
        path: String,
    },
    /// Handed to the browser as a download named `name`.
    Downloaded {
        /// The download's name.
        name: String,
    },
    /// The user closed the file dialog without choosing a place.
    Cancelled {
        /// The suggested file name.
        name: String,
    },
    /// Not saved, and why.
    Failed {
        /// The suggested file name.
        name: String,
        /// One line for the user.
        message: String,
    },
}

/// The last save's report and a counter bumped with every report (native saves finish on a
/// worker thread, hence the lock).
static LAST_SAVE: std::sync::Mutex<(u64, Option<SaveReport>)> = std::sync::Mutex::new((0, None));

/// Record what became of a save (called by each target's `save_file`).
pub(crate) fn report_save(report: SaveReport) {
    if let Ok(mut last) = LAST_SAVE.lock() {
        last.0 = last.0.wrapping_add(1);
        last.1 = Some(report);
    }
}

/// The number of saves reported so far and the last report.
pub fn last_save() -> (u64, Option<SaveReport>) {
    LAST_SAVE.lock().map_or((0, None), |last| last.clone())
}
