#!/usr/bin/env bash
# Wording check over every tracked Rust and Markdown file: the code and the docs describe the
# product as it is, so they name no work session or issue number, cite NXP's Sensor Fusion
# user guide by title and section rather than by a nickname, and state measurements as facts of
# a run rather than of the computer they ran on. Prints each hit as FILE:LINE:TEXT and exits 1 if any.
#
#   bash scripts/check_wording.sh            # from anywhere in the project
#
# Patterns are case-insensitive extended regular expressions. A random-number seed is fine
# ("PRNG seed", "seed set 0", `--seed 7`); fuzzing seeds are fine too (the plural does not match:
# the pattern ends at a word boundary).
set -euo pipefail
cd "$(dirname "$0")/.."

patterns=(
    '(\b|_)sessions?[ _][0-9]'
    '(\b|_)issues?[ _][0-9]'
    '\(issue'
    '\bthe +seed\b'
    "\\bseed's"
    '\bseed +(eqn|equation|section|chapter|figure|table)'
    '\bthis 2-core machine'
    '\bthis machine\b'
)
args=()
for p in "${patterns[@]}"; do args+=(-e "$p"); done

files=()
while IFS= read -r -d '' f; do
    [[ -f "$f" ]] && files+=("$f")
done < <(git ls-files -z -- '*.rs' '*.md')

if [[ ${#files[@]} -eq 0 ]]; then
    echo "check_wording: no tracked *.rs or *.md files found" >&2
    exit 1
fi

# grep exits 1 when nothing matches: that is the pass.
if hits=$(grep -n -i -E -H "${args[@]}" -- "${files[@]}"); then
    printf '%s\n' "$hits"
    echo "check_wording: $(printf '%s\n' "$hits" | wc -l) hit(s): reword them (see CONTRIBUTING.md, \"Wording\")" >&2
    exit 1
fi
echo "check_wording: no hits in ${#files[@]} files"
