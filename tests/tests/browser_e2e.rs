//! Runs the browser end-to-end suite (`tests/e2e/run.mjs`: headless Chromium + playwright-core
//! against the served `web/dist`) when its tools are present; otherwise prints a notice and
//! skips. With `IMULAB_REQUIRE_BROWSER=1` a missing tool fails the test instead (CI).
//!
//! Prepare with `scripts/install_test_tools.sh` and `scripts/build_web.sh` (this test uses the
//! web build that is there; it does not rebuild it).

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from(".."), Path::to_path_buf)
}

fn node_available() -> bool {
    Command::new("node")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn browser_end_to_end() {
    let require = std::env::var("IMULAB_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    let root = repo_root();
    let dist = std::env::var_os("IMULAB_DIST").map_or_else(|| root.join("web/dist"), PathBuf::from);
    let chromium = std::env::var_os("IMULAB_CHROMIUM")
        .map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from);

    let mut missing = Vec::new();
    if !dist.join("index.html").is_file() || !dist.join("imulab_web_bg.wasm").is_file() {
        missing.push(format!(
            "the web build in {} (scripts/build_web.sh)",
            dist.display()
        ));
    }
    if !chromium.is_file() {
        missing.push(format!(
            "{} (scripts/install_test_tools.sh)",
            chromium.display()
        ));
    }
    if !node_available() {
        missing.push("node (scripts/install_test_tools.sh)".to_owned());
    }
    if !root.join("tests/e2e/node_modules/playwright-core").is_dir() {
        missing.push(
            "tests/e2e/node_modules/playwright-core (scripts/install_test_tools.sh)".to_owned(),
        );
    }
    if !missing.is_empty() {
        let message = format!("browser e2e: missing {}", missing.join(", "));
        assert!(!require, "{message} (IMULAB_REQUIRE_BROWSER=1)");
        eprintln!("notice: skipping the browser end-to-end tests: {message}");
        return;
    }

    // The suite's output (one line per test, metrics, the summary) goes straight to the
    // terminal.
    let status = Command::new("node")
        .arg(root.join("tests/e2e/run.mjs"))
        .current_dir(&root)
        .env("IMULAB_DIST", &dist)
        .env("IMULAB_CHROMIUM", &chromium)
        .status();
    match status {
        Ok(s) => assert!(
            s.success(),
            "browser e2e failed ({s}); see its output above"
        ),
        Err(e) => panic!("could not run node tests/e2e/run.mjs: {e}"),
    }
}
