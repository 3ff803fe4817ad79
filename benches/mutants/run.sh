#!/usr/bin/env bash
# Mutation testing of imulab_core with cargo-mutants: each mutant (an operator flipped, a
# function body replaced by a default, …) must make some test fail. A benchmark of the test
# suite's strength, not part of CI: on 2 cores a whole area takes hours, so run one area (or a
# diff) at a time.
#
#   bash benches/mutants/run.sh AREA [extra cargo-mutants options]
#     AREA: rotation | calibration | formats | filter | geomag | diff (mutants in `git diff main`)
#   bash benches/mutants/run.sh rotation --shard 0/8 --sharding round-robin
#     a sample: every 8th mutant (shards 1/8 … 7/8 on later runs complete the area)
#
# Installs cargo-mutants (pinned) into target/tools if it is not on PATH. Results go to
# target/mutants/AREA/mutants.out/ (caught.txt, missed.txt, timeout.txt, unviable.txt); the last
# lines printed are the counts and the killed share, which RELIABILITY.md's mutation table holds.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
VERSION=27.1.0
AREA="${1:?give an area: rotation, calibration, formats, filter, geomag or diff}"
shift

if ! command -v cargo-mutants >/dev/null 2>&1; then
    TOOLS="$ROOT/target/tools"
    if [[ ! -x "$TOOLS/bin/cargo-mutants" ]]; then
        echo "mutants: installing cargo-mutants $VERSION into $TOOLS" >&2
        cargo install --locked cargo-mutants --version "$VERSION" --root "$TOOLS"
    fi
    export PATH="$TOOLS/bin:$PATH"
fi

OUT="$ROOT/target/mutants/$AREA"
mkdir -p "$OUT"
args=(--package imulab_core --output "$OUT" --timeout-multiplier 3 --test-workspace false)
# Each area is tested by the tests written for it (the library's unit tests, the area's
# integration tests and the fuzz regressions), not the whole suite: a mutant must be caught where its code is tested,
# and on two cores the whole suite per mutant would take days.
tests=(--lib)
add_tests() { for t in "$@"; do tests+=(--test "$t"); done; }
case "$AREA" in
    rotation)
        args+=(--file 'core/src/rotation/**')
        add_tests rotation_algebra rotation_convert rotation_euler prop_rotation conventions \
            fuzz_regressions
        ;;
    calibration)
        args+=(--file 'core/src/calibration/**')
        add_tests calibration_accuracy calibration_degenerate calibration_export calibration_imu \
            calibration_imu_recording \
            calibration_large calibration_live calibration_magneto calibration_quality \
            calibration_synthetic prop_calibration fuzz_regressions
        ;;
    formats)
        args+=(--file 'core/src/formats/**')
        add_tests formats_bad_input formats_baud formats_live_protocols formats_live_streams \
            formats_real formats_stream formats_synthetic formats_utf16 fuzz_regressions
        ;;
    filter)
        args+=(--file 'core/src/filter/**')
        add_tests filter_earth_low_pass filter_family filter_gyro_error filter_imulab filter_imulab_convergence \
            filter_imulab_heading_scale filter_imulab_heading_test filter_imulab_scale \
            filter_mahony filter_offline_compact filter_real_data filter_sim_sweep fuzz_regressions
        ;;
    # The coefficient table is data: its literals are checked by the test values, not mutated.
    geomag)
        args+=(--file 'core/src/geomag/mod.rs')
        add_tests geomag_wmm
        ;;
    diff)
        git diff main > "$OUT/diff.patch"
        args+=(--in-diff "$OUT/diff.patch")
        tests=()
        ;;
    *) echo "mutants: unknown area $AREA" >&2; exit 2 ;;
esac

# Calibration and filter: the test selection also goes to the build (`--cargo-arg` reaches both
# `cargo test --no-run` and `cargo test`), so each mutant links the area's dozen test binaries,
# not all of the crate's ~45.
case "$AREA" in
    calibration | filter)
        for t in "${tests[@]}"; do args+=("--cargo-arg=$t"); done
        tests=()
        ;;
esac

status=0
cargo mutants "${args[@]}" "$@" -- "${tests[@]}" || status=$?
# cargo-mutants exits 2 when mutants were missed, 3 on timeouts: the counts below say which.
dir="$OUT/mutants.out"
# `grep -c` prints 0 and fails on an empty file: one number either way.
count() { local n=0; [[ -f "$dir/$1.txt" ]] && n=$(grep -c . "$dir/$1.txt" || true); echo "${n:-0}"; }
caught=$(count caught); missed=$(count missed); timeout=$(count timeout); unviable=$(count unviable)
viable=$((caught + missed + timeout))
echo "mutants $AREA: caught $caught, missed $missed, timeout $timeout, unviable $unviable"
if [[ $viable -gt 0 ]]; then
    echo "mutants $AREA: killed $(( (caught + timeout) * 100 / viable )) % of $viable viable mutants"
fi
[[ -s "$dir/missed.txt" ]] && { echo "mutants $AREA: survivors:"; cat "$dir/missed.txt"; }
exit $(( status == 2 || status == 3 ? 0 : status ))
