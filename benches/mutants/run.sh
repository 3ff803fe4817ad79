#!/usr/bin/env bash
# Mutation testing of imulab_core with cargo-mutants: each mutant (an operator flipped, a
# function body replaced by a default, …) must make some test fail. A benchmark of the test
# suite's strength, not part of CI: on 2 cores a whole area takes hours, so run one area (or a
# diff) at a time.
#
#   bash benches/mutants/run.sh AREA [extra cargo-mutants options]
#     AREA: rotation | calibration | formats | filter | geomag | diff (mutants in `git diff main`)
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
args=(--package imulab_core --output "$OUT" --timeout-multiplier 3 --jobs 1 --test-workspace false)
case "$AREA" in
    rotation) args+=(--file 'core/src/rotation/**') ;;
    calibration) args+=(--file 'core/src/calibration/**') ;;
    formats) args+=(--file 'core/src/formats/**') ;;
    filter) args+=(--file 'core/src/filter/**') ;;
    # The coefficient table is data: its literals are checked by the test values, not mutated.
    geomag) args+=(--file 'core/src/geomag/mod.rs') ;;
    diff)
        git diff main > "$OUT/diff.patch"
        args+=(--in-diff "$OUT/diff.patch")
        ;;
    *) echo "mutants: unknown area $AREA" >&2; exit 2 ;;
esac

status=0
cargo mutants "${args[@]}" "$@" || status=$?
# cargo-mutants exits 2 when mutants were missed, 3 on timeouts: the counts below say which.
dir="$OUT/mutants.out"
count() { [[ -f "$dir/$1.txt" ]] && grep -c . "$dir/$1.txt" || echo 0; }
caught=$(count caught); missed=$(count missed); timeout=$(count timeout); unviable=$(count unviable)
viable=$((caught + missed + timeout))
echo "mutants $AREA: caught $caught, missed $missed, timeout $timeout, unviable $unviable"
if [[ $viable -gt 0 ]]; then
    echo "mutants $AREA: killed $(( (caught + timeout) * 100 / viable )) % of $viable viable mutants"
fi
[[ -s "$dir/missed.txt" ]] && { echo "mutants $AREA: survivors:"; cat "$dir/missed.txt"; }
exit $(( status == 2 || status == 3 ? 0 : status ))
