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
cargo test --workspace --locked
