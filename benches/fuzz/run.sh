#!/usr/bin/env bash
# The fuzz budget run (RELIABILITY.md, "Fuzzing"): builds the cargo-fuzz targets of core/fuzz
# (nightly, libFuzzer, release with debug assertions and overflow checks), runs each for a fixed
# budget, one process at a time, minimises its corpus (`cargo fuzz cmin`) and prints a summary.
#
#   FUZZ_SECS=60 bash benches/fuzz/run.sh            # every target, 60 s each (the default)
#   FUZZ_SECS=20 FUZZ_TARGETS="packet filters" bash benches/fuzz/run.sh
#
# Crash inputs land in core/fuzz/artifacts/<target>/; once the bug is fixed, copy the input to
# core/fuzz/regressions/<target>/ so that the stable test (core/fuzz_checks/tests/replay.rs)
# replays it. Needs: rustup's nightly toolchain and `cargo install cargo-fuzz --locked`.
set -euo pipefail
cd "$(dirname "$0")/../../core/fuzz"

secs=${FUZZ_SECS:-60}
targets=${FUZZ_TARGETS:-"stream_chunks line_protocol packet convert_input calib_fits filters"}
# Inputs of at most 512 bytes (enough for every layout the checks decode: 200-point clouds,
# 256-step filter streams, over-long lines against a 64-byte cap) keep the corpus small.
max_len=${FUZZ_MAX_LEN:-512}
# After `cmin`, a corpus over this many KB is cut to its smallest inputs up to it (the
# committed corpus stays tens of KB a target; the replay test runs all of it).
cap_kb=${FUZZ_CORPUS_KB:-48}

cargo +nightly fuzz build
summary=()
for t in $targets; do
    mkdir -p "corpus/$t" "artifacts/$t"
    log="artifacts/$t/run.log"
    before=$(find "artifacts/$t" -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
    echo "== $t: ${secs} s"
    status=0
    cargo +nightly fuzz run "$t" "corpus/$t" -- \
        -max_total_time="$secs" -max_len="$max_len" -print_final_stats=1 -timeout=10 \
        -rss_limit_mb=1024 >"$log" 2>&1 || status=$?
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    peak=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
    after=$(find "artifacts/$t" -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
    crashes=$((after - before))
    if [ "$status" -ne 0 ]; then
        echo "   $t stopped with status $status (see $log):"
        grep -m3 -E 'panicked|ERROR|SUMMARY' "$log" | sed 's/^/     /' || true
    fi
    cargo +nightly fuzz cmin "$t" "corpus/$t" -- -max_len="$max_len" >"artifacts/$t/cmin.log" 2>&1 ||
        echo "   cmin of $t failed (see artifacts/$t/cmin.log)"
    cut=0
    total=0
    while read -r size file; do
        total=$((total + size))
        if [ "$total" -gt $((cap_kb * 1024)) ]; then
            rm -f "$file"
            cut=$((cut + 1))
        fi
    done < <(find "corpus/$t" -type f -printf '%s %p\n' | sort -n)
    [ "$cut" -eq 0 ] || echo "   corpus of $t over ${cap_kb} KB: $cut largest inputs left out"
    files=$(find "corpus/$t" -type f | wc -l)
    bytes=$(find "corpus/$t" -type f -printf '%s\n' | awk '{s += $1} END {print s + 0}')
    summary+=("$(printf '%-14s %6s s %12s execs %8s execs/s %6s MB peak %3s crashes %5s files %8s B' \
        "$t" "$secs" "$execs" "$rate" "$peak" "$crashes" "$files" "$bytes")")
done
echo
echo "target         budget        execs       rate        peak RSS   crashes  corpus (minimised)"
printf '%s\n' "${summary[@]}"
