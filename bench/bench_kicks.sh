#!/usr/bin/env bash
# Interleaved runs of two bench_engine binaries (reference first) on one core: the cases of
# docs/performance.md, "Kicks at high K". Usage: bench/bench_kicks.sh REF NEW [RUNS (3)] [CORE (1)]
# KICKGAS_KICK_KERNEL=auto|scalar|portable|avx2|avx512 in the environment forces the drift-and-kick
# kernel of both binaries (of those that read it; docs/performance.md).
set -euo pipefail
ref=$1 new=$2 runs=${3:-3} core=${4:-1}
cases=("elastic_phi0.2 100 20" "driven_a0.9_phi0.2_K10 100 20" "driven_a0.9_phi0.2_K100 50 20"
       "driven_a0.9_phi0.2_K1000 20 5" "driven_a0.9_phi0.05_K1000 20 5" "driven3d_a0.9_phi0.2_K1000 10 5")
for c in "${cases[@]}"; do
  read -r name cpp eq <<< "$c"
  for r in $(seq "$runs"); do
    for b in "$ref" "$new"; do
      printf '%s ' "$([ "$b" = "$ref" ] && echo ref || echo new)"
      taskset -c "$core" "$b" --case "$name" --collisions-per-particle "$cpp" --equilibration "$eq"
    done
  done
done
