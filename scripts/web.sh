#!/usr/bin/env bash
# Build the release web app and serve it on http://127.0.0.1:8080 (PORT=… to change).
# Installs what the build needs on a fresh machine (see scripts/build_web.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PATH="$HOME/.cargo/bin:$PATH"
scripts/build_web.sh
PORT="${PORT:-8080}"
echo "web: open http://127.0.0.1:$PORT/ (Ctrl-C to stop)"
exec cargo run -q -p imulab_web --bin imulab-serve --release -- --dir web/dist --port "$PORT"
