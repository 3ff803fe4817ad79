//! Where the real recordings are (`../shared/data`), and what a test does without them.
//!
//! `IMULAB_REQUIRE_DATA=1` (CI sets it; `scripts/test.sh` sets it whenever `../shared/data`
//! exists) turns a missing directory or file into a failed test. Otherwise the test skips and
//! says so twice: a line on stderr (cargo shows it with `--nocapture`) and a file named for the
//! test in `target/tmp/imulab-skipped-data-tests/`, which `scripts/test.sh` lists in one line
//! at the end of the run.
#![allow(
    clippy::allow_attributes,
    dead_code,
    reason = "each test binary uses a different subset of the helpers"
)]

use std::path::{Path, PathBuf};

/// The environment variable that makes missing data a failure.
pub const REQUIRE_DATA_VAR: &str = "IMULAB_REQUIRE_DATA";

/// `../shared/data` relative to the workspace root; from a git worktree nested deeper, the
/// nearest ancestor's `shared/data`. `None` when absent (after [`missing`]: a failure when
/// data is required).
pub fn data_dir() -> Option<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let found = manifest
        .ancestors()
        .skip(1)
        .map(|dir| dir.join("shared/data"))
        .find(|dir| dir.is_dir());
    if found.is_none() {
        missing(&manifest.join("../../shared/data"));
    }
    found
}

/// A directory or file under `../shared/data` (`rel`), `None` when it is absent.
pub fn data_path(rel: &str) -> Option<PathBuf> {
    let path = data_dir()?.join(rel);
    if path.exists() {
        Some(path)
    } else {
        missing(&path);
        None
    }
}

/// Read a file under `../shared/data`, `None` when it cannot be read.
pub fn read(rel: &str) -> Option<Vec<u8>> {
    let path = data_path(rel)?;
    match std::fs::read(&path) {
        Ok(bytes) => Some(bytes),
        Err(e) => {
            missing(&path);
            eprintln!("  ({e})");
            None
        }
    }
}

/// The running test's name: libtest names each test's thread after it (`main` when the tests
/// run on the main thread), prefixed with the test binary's name.
fn current_test() -> String {
    let thread = std::thread::current();
    let name = thread.name().filter(|n| *n != "main").unwrap_or("a test");
    format!("{}::{name}", env!("CARGO_CRATE_NAME"))
}

/// The running test cannot run without `path`: panic when data is required, else note the
/// skip.
pub fn missing(path: &Path) {
    let test = current_test();
    let required = std::env::var(REQUIRE_DATA_VAR).is_ok_and(|v| v == "1");
    assert!(
        !required,
        "{test}: {} is missing and {REQUIRE_DATA_VAR}=1 requires it",
        path.display()
    );
    eprintln!("NOTICE: {test} skipped: {} not found", path.display());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("imulab-skipped-data-tests");
    // The note is for the summary line; a test that cannot write it still skips.
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(dir.join(&test), format!("{}\n", path.display()));
    }
}
