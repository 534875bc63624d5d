#!/usr/bin/env bash
# The merged result is bit-identical whatever the number of ranks: the same configuration on
# 1 and on 2 or 3 ranks gives the same result file, machine-dependent datasets aside.
# Usage: ranks_test.sh KICKGAS_BINARY
set -euo pipefail
kickgas=$1
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
args=(run --alpha 0.4,0.8 --phi 0.1,0.3 --N 300 --replicas 3 --seed 99 --equilibration 10
      --production 60 --batches 4 --quiet)
mpiexec -n 1 "$kickgas" "${args[@]}" --output "$work/one.h5" --summary-json "$work/one.json" > /dev/null
mpiexec -n 2 --oversubscribe "$kickgas" "${args[@]}" --output "$work/two.h5" --summary-json "$work/two.json" > /dev/null
/usr/bin/python3 "$here/compare_results.py" "$work/one.h5" "$work/two.h5"
# On 3 ranks (a reduction tree of two levels): every observable, so histograms, arrays,
# snapshots and resolved contact fits (their jackknife sums are combined over the ranks).
args=(run --alpha 0.4 --phi 0.3 --N 200 --replicas 4 --seed 5 --equilibration 10 --production 60
      --batches 8 --observables velocity,rates,moments,collisional,structure,recollisions,snapshot --quiet)
mpiexec -n 1 "$kickgas" "${args[@]}" --output "$work/one_all.h5" > /dev/null
mpiexec -n 3 --oversubscribe "$kickgas" "${args[@]}" --output "$work/three_all.h5" > /dev/null
/usr/bin/python3 "$here/compare_results.py" "$work/one_all.h5" "$work/three_all.h5"
echo "ranks test: ok"
