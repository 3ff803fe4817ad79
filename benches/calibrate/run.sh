#!/usr/bin/env bash
# `imulab calibrate` end to end on 100,000 readings: a headerless x,y,z magnetometer dump (the
# magnetometer fit alone) and the x-io CSV the simulator writes (accelerometer too, so the joint
# fit). Prints wall and CPU (user + sys) seconds of each of 5 runs, then the dump's median wall
# time against the target (≤ 50 ms natively); exits 1 when the target is missed. On a loaded
# machine the wall figure includes waiting for a core: the CPU figure says what the work took.
#   bash benches/calibrate/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p imulab_app --bin imulab >&2
TARGET="${CARGO_TARGET_DIR:-target}"
BIN="$TARGET/release/imulab"
DIR="$TARGET/calibrate-bench"
TARGET_MS=50
mkdir -p "$DIR"
"$BIN" simulate --seconds 1000 --rate-hz 100 --out "$DIR/sim100k.csv" >&2
# Magnetometer columns 8-10 of the x-io layout, 3 decimals, space separated.
awk -F, 'NR > 1 { printf "%.3f %.3f %.3f\n", $8, $9, $10 }' "$DIR/sim100k.csv" > "$DIR/mag100k.txt"
echo "load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
dump_ms=()
for file in "$DIR/mag100k.txt" "$DIR/sim100k.csv"; do
    for _ in 1 2 3 4 5; do
        # bash's own `time` (no extra process in the measurement): wall, user and sys seconds.
        TIMEFORMAT='%3R %3U %3S'
        timing=$( { time "$BIN" calibrate "$file" > /dev/null 2> "$DIR/err.txt"; } 2>&1 ) \
            || { cat "$DIR/err.txt" >&2; exit 1; }
        read -r wall user sys <<< "$timing"
        ms=$(awk -v w="$wall" 'BEGIN { printf "%d", w * 1000 + 0.5 }')
        echo "$(basename "$file"): $ms ms wall, $user + $sys s CPU"
        if [ "$file" = "$DIR/mag100k.txt" ]; then dump_ms+=("$ms"); fi
    done
done
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
median=$(printf '%s\n' "${dump_ms[@]}" | sort -n | sed -n 3p)
if [ "$median" -le "$TARGET_MS" ]; then
    echo "mag100k.txt median wall $median ms: target ≤ $TARGET_MS ms met"
else
    echo "mag100k.txt median wall $median ms: target ≤ $TARGET_MS ms NOT met"
    exit 1
fi
