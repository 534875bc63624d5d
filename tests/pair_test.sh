#!/usr/bin/env bash
# kickgas pair end to end: the result is bit-identical on 1 and 2 ranks, merging two halves of
# the replicas equals the whole, and bad input exits 2 naming the option.
# Usage: pair_test.sh KICKGAS_BINARY ranks|input (the two halves, each a ctest of its own)
set -euo pipefail
kickgas=$1
part=$2
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
if [[ $part == ranks ]]; then
args=(pair --alpha 0,0.6 --phi 0.05 --kicks-per-collision 20 --collapse-guard rotation-no-recollision
      --trials 3000 --batches 4 --seed 5 --quiet)
mpiexec -n 1 "$kickgas" "${args[@]}" --replicas 4 --output "$work/one.h5" --summary-json "$work/one.json" > /dev/null
mpiexec -n 2 --oversubscribe "$kickgas" "${args[@]}" --replicas 4 --output "$work/two.h5" --summary-json "$work/two.json" > /dev/null
/usr/bin/python3 "$here/compare_results.py" "$work/one.h5" "$work/two.h5"
cmp "$work/one.json" "$work/two.json"
"$kickgas" "${args[@]}" --replicas 2 --output "$work/a.h5" > "$work/a.txt"
# kickgas summary of a pair file prints the scene's table, as the run did.
"$kickgas" summary "$work/a.h5" | cmp - "$work/a.txt"
"$kickgas" "${args[@]}" --replicas 2 --first-replica 2 --output "$work/b.h5" > /dev/null
"$kickgas" merge -o "$work/ab.h5" "$work/a.h5" "$work/b.h5" > /dev/null
/usr/bin/python3 "$here/compare_results.py" "$work/one.h5" "$work/ab.h5"
# A pair file does not merge with a run file (their configurations differ).
"$kickgas" run --alpha 0.6 --phi 0.05 --N 50 --production 4 --equilibration 1 --batches 2 --quiet --output "$work/run.h5" > /dev/null
if "$kickgas" merge -o "$work/bad.h5" "$work/a.h5" "$work/run.h5" 2> /dev/null; then echo "merged a pair file with a run file"; exit 1; fi
echo "pair test (ranks, merge): ok"
exit 0
fi
expect_bad() {  # expect_bad OPTION ARGS...: exit status 2 and the option named on stderr
  local option=$1; shift
  local status=0
  "$kickgas" pair "$@" > /dev/null 2> "$work/err" || status=$?
  if [[ $status -ne 2 ]] || ! grep -q -- "$option" "$work/err"; then
    echo "kickgas pair $*: status $status, stderr: $(cat "$work/err") (expected 2 naming $option)"; exit 1
  fi
}
expect_bad --alpha --alpha 1.5
expect_bad --trials --trials 3 --batches 4
expect_bad --interruption --interruption never
expect_bad --horizon --horizon 0
expect_bad --separation-radius --interruption radius --separation-radius 0.5
expect_bad --collapse-guard --collapse-guard spin
expect_bad --kicks-per-collision --kicks-per-collision 0
expect_bad --output --output /nonexistent/x.h5
: > "$work/exists.h5"
expect_bad "$work/exists.h5" --output "$work/exists.h5"   # an existing file is refused without --overwrite
expect_bad --phi --phi 0
echo "pair test (bad input): ok"
