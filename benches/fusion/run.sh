#!/usr/bin/env bash
# BROAD fusion benchmark: imulab's filters (Rust, release) and the reference implementations
# (vqf.VQF default parameters, vqf.offlineVQF, ahrs Mahony/Madgwick default gains) on the same
# 18 trials with the same metrics, then the table into BENCHMARKS.md (between <!-- fusion:begin -->
# and <!-- fusion:end -->: "Orientation accuracy on BROAD, tuned").
#
#   bash benches/fusion/run.sh            # from the project root; needs ../shared/data/broad
#
# Also cross-checks the metrics: the Rust runner writes imulab's quaternions for three trials,
# the Python script scores them with its own (numpy) implementation of BROAD's metrics, and the
# table reports the largest difference.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-target/fusion}
mkdir -p "$OUT/dump"
rm -f "$OUT"/dump/*.csv
cargo build --release -p imulab_core --example broad
BIN=target/release/examples/broad
LOAD=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo unknown)
"$BIN" --offline --out "$OUT/imulab.json"
"$BIN" --filter imulab --trials 01,21,32 --dump "$OUT/dump" --out "$OUT/dump.json"
python3 benches/fusion/broad_reference.py --score-csv "$OUT/dump" --out "$OUT/reference.json"
python3 benches/fusion/table.py "$OUT/imulab.json" "$OUT/reference.json" \
    --benchmarks BENCHMARKS.md --command "bash benches/fusion/run.sh" --load "$LOAD"
