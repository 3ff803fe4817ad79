#!/usr/bin/env bash
# Streaming scale benchmark: `imulab fuse` (online and --offline) and `imulab info` on x-io CSV
# recordings of 1M and 10M samples (100 Hz: about 2.8 h and 28 h), each under GNU time, printing
# samples/s and the peak memory (max RSS) so that growth with the length shows.
#
# The recordings are 100 s of `imulab simulate --digits 9` repeated with the time shifted (fast to make,
# regular 100 Hz timestamps); they go to target/scale/ and are never committed.
#
# Usage: bash benches/scale/run.sh [SIZES...]   (default: 1000000 10000000)
#   IMULAB_BIN=path   use this binary instead of building target/release/imulab
#   NO_WRITE=1        print the table only; otherwise it replaces the lines between
#                     <!-- scale:start --> and <!-- scale:end --> in BENCHMARKS.md
#   GZ=1              also run each command on a gzip-compressed copy
set -euo pipefail

root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
data="$root/target/scale"
mkdir -p "$data"

if [[ -z "${IMULAB_BIN:-}" ]]; then
    cargo build --release -p imulab_app --bin imulab >&2
    IMULAB_BIN="$root/target/release/imulab"
fi
if [[ ! -x /usr/bin/time ]]; then
    echo "GNU time is missing: apt-get install -y time" >&2
    exit 1
fi

sizes=("$@")
[[ ${#sizes[@]} -eq 0 ]] && sizes=(1000000 10000000)

block_rows=10000 # 100 s at 100 Hz
base="$data/base_100s.csv"
if [[ ! -s "$base" ]]; then
    "$IMULAB_BIN" simulate --seconds 100 --seed 7 --rate-hz 100 --digits 9 --out "$base" >&2
fi

# $1 samples -> the file with that many samples (a multiple of the 10,000-row block).
make_file() {
    local n=$1 f="$data/xio_$1.csv"
    if [[ ! -s "$f" ]]; then
        local blocks=$(( (n + block_rows - 1) / block_rows ))
        echo "generating $f ($blocks blocks)" >&2
        # The header once, then the block's rows `blocks` times, time shifted by 100 s a block.
        mawk -F, -v OFS=, -v blocks="$blocks" -v n="$n" '
            NR == 1 { print; next }
            { rows[NR - 1] = $0; times[NR - 1] = $1 }
            END {
                count = NR - 1; written = 0
                for (b = 0; b < blocks; b++) {
                    off = b * 100
                    for (i = 1; i <= count && written < n; i++) {
                        line = rows[i]; sub(/^[^,]*/, "", line)
                        printf "%.2f%s\n", times[i] + off, line
                        written++
                    }
                }
            }' "$base" > "$f.tmp"
        mv "$f.tmp" "$f"
    fi
    echo "$f"
}

# GNU time's output -> "seconds max_rss_kb"
measure() {
    local log
    log=$(mktemp)
    /usr/bin/time -v "$@" > /dev/null 2> "$log" || { cat "$log" >&2; rm -f "$log"; return 1; }
    local wall rss
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$log")
    rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$log")
    rm -f "$log"
    # h:mm:ss or m:ss.ss -> seconds
    awk -v w="$wall" -v r="$rss" 'BEGIN { n = split(w, p, ":"); s = 0;
        for (i = 1; i <= n; i++) s = s * 60 + p[i]; printf "%.2f %d\n", s, r }'
}

load_start=$(awk '{print $1}' /proc/loadavg)
rows=()
for n in "${sizes[@]}"; do
    f=$(make_file "$n")
    inputs=("$f")
    if [[ -n "${GZ:-}" ]]; then
        [[ -s "$f.gz" ]] || gzip -1 -c "$f" > "$f.gz"
        inputs+=("$f.gz")
    fi
    for input in "${inputs[@]}"; do
        kind=csv
        [[ "$input" == *.gz ]] && kind=csv.gz
        for cmd in "fuse" "fuse --offline" "info"; do
            # shellcheck disable=SC2086
            read -r secs rss_kb < <(measure "$IMULAB_BIN" $cmd "$input")
            rate=$(awk -v n="$n" -v s="$secs" 'BEGIN { printf "%.2f", n / s / 1e6 }')
            rss_mb=$(awk -v r="$rss_kb" 'BEGIN { printf "%.0f", r / 1024 }')
            printf '%-10s %-7s %-15s %7ss %8s M/s %7s MB\n' "$n" "$kind" "$cmd" "$secs" "$rate" "$rss_mb" >&2
            rows+=("| $(printf "%'d" "$n" 2>/dev/null || echo "$n") | $kind | \`imulab $cmd\` | $secs | $rate | $rss_mb |")
        done
    done
done

command="bash benches/scale/run.sh ${sizes[*]}"
[[ -n "${GZ:-}" ]] && command="GZ=1 $command"
table="Command: \`$command\` ($(date -u +%Y-%m-%d), $(git rev-parse --short HEAD))
Machine: $(nproc) cores, $(free -g | awk '/Mem:/ {print $2+1}') GB, $(uname -sr); load average $load_start at the start (the cores are shared: wall times vary with it).

| samples | file | command | wall (s) | M samples/s | max RSS (MB) |
|---:|---|---|---:|---:|---:|"
for r in "${rows[@]}"; do table+=$'\n'"$r"; done
echo "$table"

if [[ -z "${NO_WRITE:-}" ]]; then
    doc="$root/BENCHMARKS.md"
    if ! grep -q '<!-- scale:start -->' "$doc"; then
        echo "BENCHMARKS.md has no <!-- scale:start --> marker" >&2
        exit 1
    fi
    tmp=$(mktemp)
    TABLE="$table" awk '
        /<!-- scale:start -->/ { print; print ENVIRON["TABLE"]; skip = 1; next }
        /<!-- scale:end -->/ { skip = 0 }
        !skip { print }' "$doc" > "$tmp"
    mv "$tmp" "$doc"
    echo "wrote the table into BENCHMARKS.md" >&2
fi
