#!/usr/bin/env bash
# The checks to run before every commit (CI runs them too): formatting, clippy on native and
# wasm32 with warnings denied, the dependency-direction check. `scripts/test.sh` runs the tests.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo clippy -p imulab_core -p imulab_app -p imulab_web --target wasm32-unknown-unknown --locked -- -D warnings
cargo test -p imulab_tests --test architecture --locked
