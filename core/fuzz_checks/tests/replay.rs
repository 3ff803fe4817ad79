//! Replays every committed fuzz input through the check its target runs, on the stable
//! toolchain: the minimised corpus (`core/fuzz/corpus/<target>/`) and the inputs that once
//! crashed (`core/fuzz/regressions/<target>/`, each a fixed bug). A failure names the file;
//! reproduce it with `cargo +nightly fuzz run <target> <file>` in `core/fuzz`.

use std::path::{Path, PathBuf};

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz")
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

/// Replay every input of `kind` (`corpus` or `regressions`); the number replayed per target.
fn replay(kind: &str) -> Vec<(&'static str, usize)> {
    let mut counts = Vec::new();
    let mut failures = Vec::new();
    for (target, check) in imulab_fuzz_checks::TARGETS {
        let mut count = 0;
        for path in files(&fuzz_dir().join(kind).join(target)) {
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            if std::panic::catch_unwind(|| check(&bytes)).is_err() {
                failures.push(path.display().to_string());
            }
            count += 1;
        }
        counts.push((*target, count));
    }
    assert!(failures.is_empty(), "failing {kind} inputs: {failures:#?}");
    counts
}

#[test]
fn every_corpus_input_passes_its_check() {
    // The corpus is committed and minimised (278 to 1,424 inputs a target when last
    // minimised): a target with few means a wrong path or a lost corpus.
    for (target, n) in replay("corpus") {
        assert!(n >= 100, "only {n} corpus inputs replayed for {target}");
    }
}

/// Every input that once crashed a target, by target: the finds RELIABILITY.md lists. Adding
/// a regression input means adding it here too, so a lost or misplaced file fails the test.
const REGRESSIONS: [(&str, usize); 6] = [
    ("stream_chunks", 2),
    ("line_protocol", 0),
    ("packet", 0),
    ("convert_input", 1),
    ("calib_fits", 5),
    ("filters", 4),
];

#[test]
fn every_regression_input_passes_its_check() {
    let mut replayed = replay("regressions");
    replayed.sort_unstable();
    let mut expected = REGRESSIONS.to_vec();
    expected.sort_unstable();
    assert_eq!(replayed, expected, "regression inputs replayed per target");
}

#[test]
fn every_target_has_a_corpus_and_a_fuzz_target() {
    for (target, _) in imulab_fuzz_checks::TARGETS {
        assert!(
            !files(&fuzz_dir().join("corpus").join(target)).is_empty(),
            "no corpus for {target}"
        );
        assert!(
            fuzz_dir()
                .join("fuzz_targets")
                .join(format!("{target}.rs"))
                .is_file(),
            "no fuzz target {target}"
        );
    }
}
