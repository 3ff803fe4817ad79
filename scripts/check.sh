#!/usr/bin/env bash
# The checks to run before every commit (CI runs them too, before the tests), fastest first:
# formatting, the wording check, clippy on native and on wasm32 with warnings denied, the API
# docs with warnings denied, and the dependency-direction check. `scripts/test.sh` runs the tests.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { echo "== check: $*" >&2; }

# The wasm32 clippy step needs the target; on a fresh machine CI runs this before
# scripts/build_web.sh has installed it.
if command -v rustup >/dev/null && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    step "installing the wasm32-unknown-unknown target"
    rustup target add wasm32-unknown-unknown
fi

step "cargo fmt"
cargo fmt --all -- --check
step "wording"
bash scripts/check_wording.sh
step "clippy (native)"
cargo clippy --workspace --all-targets --locked -- -D warnings
step "clippy (wasm32)"
cargo clippy -p imulab_core -p imulab_app -p imulab_web --target wasm32-unknown-unknown --locked -- -D warnings
step "cargo doc"
RUSTDOCFLAGS="${RUSTDOCFLAGS:-} -D warnings" cargo doc --workspace --no-deps --locked
step "architecture"
cargo test -p imulab_tests --test architecture --locked
