#!/usr/bin/env bash
# The speed-accuracy study end to end on its smoke table (docs/speed-vs-accuracy.md): runs
# jobs/speed_accuracy.sh with the built binary, then checks that analysis/speed_accuracy.py wrote
# the page with its K, N and knob sections and its figures.
#   tests/speed_accuracy_test.sh KICKGAS   (or KICKGAS_BINARY in the environment)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-${KICKGAS_BINARY:?pass the kickgas binary}}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export MPLBACKEND=Agg
"$repo/jobs/speed_accuracy.sh" --out "$tmp/runs" --bin "$bin" --jobs 2 --doc "$tmp/doc/sa.md" \
  "$repo/jobs/scans/speed-accuracy-smoke.tsv" >"$tmp/log" 2>&1 || { cat "$tmp/log"; exit 1; }
fail() { echo "speed_accuracy_test: $*" >&2; cat "$tmp/log" >&2; exit 1; }
n=$(ls "$tmp"/runs/*.h5 | wc -l)
[ "$n" -eq 5 ] || fail "expected 5 result files, found $n"
doc="$tmp/doc/sa.md"
for section in "## The K dependence" "### 2D α = 0, φ = 0.2, N = 64" "## The finite-size trend" \
               "### scheme at 2D α = 0, φ = 0.2, K = 30" "## Recommendations" "## Verdicts at a glance"; do
  grep -qF "$section" "$doc" || fail "no '$section' in the page"
done
# The K table has one column per K of the smoke table and a verdict in every fitted row.
grep -q '^| observable | K = 3 | K = 30 | K = 100 |' "$doc" || fail "K table columns"
grep -q '^| T/T_E | .* | \(flat\|limit\|steep\|no limit\)' "$doc" || fail "no T/T_E verdict"
for fig in bias-vs-K.png bias-vs-N.png error-vs-cost.png; do
  [ -s "$tmp/doc/sa/$fig" ] || fail "no figure $fig"
done
echo "speed_accuracy_test: ok ($n runs)"
