//! Shared helpers of the formats tests: where the real recordings are.

use std::path::PathBuf;

/// `../shared/data` relative to the workspace root (`CARGO_MANIFEST_DIR/../../shared/data`);
/// in a git worktree nested deeper, the nearest ancestor's `shared/data`. `None` (after a
/// notice) when absent, so the calling test skips.
pub fn data_dir() -> Option<PathBuf> {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let direct = manifest.join("../../shared/data");
    if direct.is_dir() {
        return Some(direct);
    }
    for dir in manifest.ancestors() {
        let candidate = dir.join("shared/data");
        if candidate.is_dir() {
            return Some(candidate);
        }
    }
    eprintln!(
        "NOTICE: {} not found; skipping real-data test",
        direct.display()
    );
    None
}

/// Read a file under the data directory, or `None` (after a notice) to skip.
pub fn read(rel: &str) -> Option<Vec<u8>> {
    let path = data_dir()?.join(rel);
    match std::fs::read(&path) {
        Ok(b) => Some(b),
        Err(e) => {
            eprintln!("NOTICE: cannot read {}: {e}; skipping", path.display());
            None
        }
    }
}
