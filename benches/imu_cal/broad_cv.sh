#!/usr/bin/env bash
# BROAD, cross-validated over trials: the gyro calibration `imulab calibrate-imu --method
# recording` learns from the other 17 trials, applied to the held-back one with `imulab fuse
# --imu-cal`, its 6D error against VQF's 6D on the raw data; each trial's own scale estimate
# and the spread of the 18 (broad_cv.py). Writes the table into BENCHMARKS.md.
#
#   bash benches/imu_cal/broad_cv.sh       # from anywhere; needs ../shared/data/broad
#   bash benches/imu_cal/broad_cv.sh --cross-axis   # the nine-entry fit; not written
#
# Niced: it runs one process at a time. PROFILE=dev uses the dev build (opt-level 1; same
# figures, slower fits) where a release build of the app is not at hand.
set -euo pipefail
cd "$(dirname "$0")/../.."
LOAD=$(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo unknown)
TARGET_DIR=${CARGO_TARGET_DIR:-target}
PROFILE=${PROFILE:-release}
nice cargo build --profile "$PROFILE" -p imulab_app --bin imulab
BIN_DIR=$PROFILE
[ "$PROFILE" = dev ] && BIN_DIR=debug
mkdir -p "$TARGET_DIR/imu-cal-broad"
# `--cross-axis` (the nine-entry fit, for comparison) prints its table without writing it.
WRITE=(--benchmarks BENCHMARKS.md)
OUT=result
if [ "${1:-}" = --cross-axis ]; then WRITE=(--cross-axis); OUT=result-cross-axis; fi
nice python3 benches/imu_cal/broad_cv.py --imulab "$TARGET_DIR/$BIN_DIR/imulab" \
    "${WRITE[@]}" --command "bash benches/imu_cal/broad_cv.sh${1:+ $1}" --load "$LOAD" \
    --json-out "$TARGET_DIR/imu-cal-broad/$OUT.json" | tee "$TARGET_DIR/imu-cal-broad/$OUT.md"
