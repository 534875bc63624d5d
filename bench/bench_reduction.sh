#!/usr/bin/env bash
# The ensemble reduction at growing replica counts: peak resident memory of each of 2 ranks
# (/usr/bin/time %M, VmHWM) and the reduction's wall time (the run summary's "reduction"),
# for tiny replicas (N = 64, 10 collisions per particle in 4 batches) with the observables
# that fill a report (structure, moments, collisional, velocity, snapshot: about 37 kB per
# replica in the result file). With a second binary (e.g. one built from main), both are run
# in turn at each size.
# Usage: bench_reduction.sh KICKGAS [REFERENCE_KICKGAS] [REPLICA COUNTS...]
set -euo pipefail
kickgas=$1
reference=${2:-}
shift $(( $# >= 2 ? 2 : 1 ))
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(10 100 1000 2000)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

run() {  # binary replicas -> "rss_rank0_MB rss_rank1_MB reduction_s"
  rm -f "$work"/rss.*
  # Each rank under /usr/bin/time, writing its peak to its own file.
  mpiexec -n 2 --oversubscribe sh -c '/usr/bin/time -f "%M" -o "$0.$OMPI_COMM_WORLD_RANK" "$@"' "$work/rss" \
    "$1" run --alpha 0.8 --phi 0.3 --N 64 --replicas "$2" --seed 1 --equilibration 2 --production 8 --batches 4 \
    --observables structure,moments,collisional,velocity,snapshot > /dev/null 2> "$work/err"
  local rss reduction
  rss=$(awk '{printf "%.1f ", $1 / 1024}' "$work/rss.0" "$work/rss.1")
  reduction=$(sed -n 's/.*reduction \([0-9.e+-]*\) s.*/\1/p' "$work/err")
  echo "$rss$reduction"
}

printf "%-10s %-10s %14s %14s %14s\n" binary replicas "rank0_MB" "rank1_MB" "reduction_s"
for r in "${counts[@]}"; do
  for bin in $reference $kickgas; do
    read -r m0 m1 red <<< "$(run "$bin" "$r")"
    printf "%-10s %-10s %14s %14s %14s\n" "$([ "$bin" = "$kickgas" ] && echo this || echo reference)" "$r" "$m0" "$m1" "$red"
  done
done
