#!/usr/bin/env bash
# The two big cases of the malformed-file corpus that are too slow to write in `cargo test`
# (RELIABILITY.md, "Malformed inputs"): a billion-character line as line 1, and the same line
# inside the data (after 200 rows, before 200 more). Each through `imulab info`, `fuse` and
# `calibrate` under /usr/bin/time (elapsed, peak RSS); the 1 GB files live in a temp dir and are
# deleted at the end. Needs ~2 GB of free disk.
#
#   bash scripts/malformed_big.sh [path/to/imulab]   (default target/debug/imulab)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
IMULAB="${1:-$ROOT/target/debug/imulab}"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
python3 - "$TMP" <<'PY'
import math, sys
d = sys.argv[1]
hdr = ("Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
       "Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n")
n, g = 400, math.pi * (3 - 5 ** 0.5)
rows = []
for i in range(n):
    z = 1 - 2 * (i + 0.5) / n; r = (1 - z * z) ** 0.5; p = g * i
    rows.append(f"{i/100:.2f},0.5,-0.25,1,0,0,1,{10+45*r*math.cos(p):.3f},{-20+45*r*math.sin(p):.3f},{30+45*z:.3f}\n")
chunk = b"x" * (1 << 20)
def line(f):
    left = 10 ** 9
    while left > 0:
        k = min(left, len(chunk)); f.write(chunk[:k]); left -= k
    f.write(b"\n")
with open(f"{d}/billion_first.csv", "wb") as f:
    line(f); f.write((hdr + "".join(rows)).encode())
with open(f"{d}/billion_inside.csv", "wb") as f:
    f.write((hdr + "".join(rows[:200])).encode()); line(f); f.write("".join(rows[200:]).encode())
PY
for f in billion_first.csv billion_inside.csv; do
    for c in info fuse calibrate; do
        set +e
        /usr/bin/time -f "%e s, peak RSS %M KiB" -o "$TMP/time" "$IMULAB" "$c" "$TMP/$f" >/dev/null 2>"$TMP/err"
        rc=$?
        set -e
        echo "$f $c: exit $rc, $(tail -1 "$TMP/time"); $(grep -v '^fused' "$TMP/err" | head -1)"
    done
done
