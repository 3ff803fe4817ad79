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

fn replay(kind: &str) -> usize {
    let mut count = 0;
    let mut failures = Vec::new();
    for (target, check) in imulab_fuzz_checks::TARGETS {
        for path in files(&fuzz_dir().join(kind).join(target)) {
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            if std::panic::catch_unwind(|| check(&bytes)).is_err() {
                failures.push(path.display().to_string());
            }
            count += 1;
        }
    }
    assert!(failures.is_empty(), "failing {kind} inputs: {failures:#?}");
    count
}

#[test]
fn every_corpus_input_passes_its_check() {
    let n = replay("corpus");
    // The corpus is committed: an empty one means the path is wrong.
    assert!(
        n >= imulab_fuzz_checks::TARGETS.len(),
        "only {n} corpus inputs"
    );
}

#[test]
fn every_regression_input_passes_its_check() {
    replay("regressions");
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
