#!/usr/bin/env bash
# `imulab calibrate` end to end on 100,000 readings: a headerless x,y,z magnetometer dump (the
# magnetometer fit alone) and the x-io CSV the simulator writes (accelerometer too, so the joint
# fit). Prints wall and CPU (user + sys) seconds of each of 5 runs; the CPU figure is the one
# to quote on a shared machine.
#   bash benches/calibrate/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p imulab_app --bin imulab >&2
BIN=target/release/imulab
DIR=target/calibrate-bench
mkdir -p "$DIR"
"$BIN" simulate --seconds 1000 --rate-hz 100 --out "$DIR/sim100k.csv" >&2
# Magnetometer columns 8-10 of the x-io layout, 3 decimals, space separated.
awk -F, 'NR > 1 { printf "%.3f %.3f %.3f\n", $8, $9, $10 }' "$DIR/sim100k.csv" > "$DIR/mag100k.txt"
for file in "$DIR/mag100k.txt" "$DIR/sim100k.csv"; do
    for _ in 1 2 3 4 5; do
        /usr/bin/time -f "$(basename "$file"): %e s wall, %U + %S s CPU" \
            "$BIN" calibrate "$file" > /dev/null 2> "$DIR/err.txt" || { cat "$DIR/err.txt" >&2; exit 1; }
        tail -1 "$DIR/err.txt"
    done
done
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
