#!/usr/bin/env bash
# Runs every test of imulab: the Rust unit, integration, CLI and UI (kittest) tests, then the
# browser end-to-end tests against a fresh release web build in headless Chromium.
# Works on a fresh machine with only the Rust toolchain: it installs what it needs
# (wasm target, wasm-bindgen-cli, Chromium, node packages) through scripts/install_test_tools.sh
# and scripts/build_web.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install_test_tools.sh
bash scripts/build_web.sh

# The browser test must run, not skip, when this script runs it.
export IMULAB_REQUIRE_BROWSER=1
# The tests that read ../shared/data must find what they read whenever it is there (CI always
# has it): a test that cannot find its file then fails instead of skipping. Without the data,
# they skip, and the line below names them.
if [[ -z "${IMULAB_REQUIRE_DATA:-}" && -d ../shared/data ]]; then
    export IMULAB_REQUIRE_DATA=1
fi
SKIPPED="${CARGO_TARGET_DIR:-target}/tmp/imulab-skipped-data-tests"
rm -rf "$SKIPPED"
report_skips() {
    if [[ -d "$SKIPPED" ]] && [[ -n "$(ls -A "$SKIPPED")" ]]; then
        echo "test.sh: $(ls "$SKIPPED" | wc -l) data tests skipped (no ../shared/data): $(ls "$SKIPPED" | tr '\n' ' ')"
    else
        echo "test.sh: no data test skipped (IMULAB_REQUIRE_DATA=${IMULAB_REQUIRE_DATA:-unset})"
    fi
}
trap report_skips EXIT
cargo test --workspace --locked
