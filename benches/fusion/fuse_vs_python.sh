#!/usr/bin/env bash
# `imulab fuse` end to end (read the CSV, filter, write the CSV) against the Python pipeline
# pandas.read_csv → vqf.VQF(Ts).updateBatch → DataFrame.to_csv, on one 1,000,000-sample
# recording, side by side in one run (target: imulab ≥ 3× faster).
#
#   bash benches/fusion/fuse_vs_python.sh        # from anywhere; REPS=5 SAMPLES=1000000
#
# The recording: `imulab simulate` (the demo configuration: smooth motion through all
# orientations with rests, gyro bias, noise, hard and soft iron) for SAMPLES samples at 100 Hz;
# its magnetometer calibrated with what `imulab calibrate --json` fits on a 60 s recording of
# the same configuration; written by pandas in the x-io layout with 6 decimals (as x-io's own
# files), ≈ 95 MB. Then `benches/fusion/fuse_vs_python.py bench` times, REPS times each and
# interleaved: `imulab fuse FILE --out OUT.csv` (default filter imulab, 9D), `imulab fuse
# --filter mahony`, and the Python pipeline (with the np.savetxt writer too: the faster of the
# two Python writers is the reference), checks the outputs (row counts, times, imulab ↔ VQF
# angle) and prints the table, also appended to target/fusion/fuse_vs_python.md and written into
# BENCHMARKS.md between <!-- fuse-vs-python:start --> and <!-- fuse-vs-python:end -->
# (NO_WRITE=1: print and append only).
# IMULAB_FUSE_TIMINGS=1 makes `imulab fuse` print its stage times (read, filter, write).
set -euo pipefail
cd "$(dirname "$0")/../.."
REPS=${REPS:-5}
SAMPLES=${SAMPLES:-1000000}
DIR=target/fusion/fuse_vs_python
mkdir -p "$DIR"
python3 -c "import numpy, pandas, vqf" 2>/dev/null || python3 -m pip install -q numpy pandas vqf
cargo build --release -p imulab_app --bin imulab
BIN=target/release/imulab
SECONDS_LONG=$(python3 -c "print($SAMPLES / 100)")
INPUT="$DIR/sim_${SAMPLES}.csv"
if [ ! -s "$INPUT" ]; then
    "$BIN" simulate --seconds 60 --out "$DIR/cal60.csv"
    "$BIN" calibrate "$DIR/cal60.csv" --json > "$DIR/cal.json"
    "$BIN" simulate --seconds "$SECONDS_LONG" --out "$DIR/raw.csv"
    python3 benches/fusion/fuse_vs_python.py prepare "$DIR/raw.csv" "$DIR/cal.json" "$INPUT"
    rm -f "$DIR/raw.csv"
fi
LOAD=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo unknown)
echo "## $(date -u '+%Y-%m-%d %H:%M UTC'), $(uname -m), $(nproc) cores" >> "$DIR/../fuse_vs_python.md"
WRITE=(--benchmarks BENCHMARKS.md)
[ -z "${NO_WRITE:-}" ] || WRITE=()
COMMAND="REPS=$REPS bash benches/fusion/fuse_vs_python.sh"
[ "$SAMPLES" = 1000000 ] || COMMAND="SAMPLES=$SAMPLES $COMMAND"
IMULAB_FUSE_TIMINGS=1 python3 benches/fusion/fuse_vs_python.py bench "$INPUT" --imulab "$BIN" \
    --reps "$REPS" --workdir "$DIR" --load "$LOAD" --savetxt --append "$DIR/../fuse_vs_python.md" \
    --command "$COMMAND" "${WRITE[@]}"
echo "Load average after: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo unknown)"
