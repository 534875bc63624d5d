#!/usr/bin/env bash
# Issue 15's cost table: the bridge engine's cost per collision at K = 1000 and 10^4 over that of
# the explicit engine at K = 10 (2D phi = 0.2 and 0.05, 3D phi = 0.2), and the explicit engine's
# ns per particle-kick at K = 1000, for two bench_engine binaries (reference first) in interleaved
# rounds on one core; CPU time of the benchmark thread, medians over the rounds.
# Usage: bench/bench_costs.sh REF NEW [ROUNDS (3)] [CORE (0)]   (about a minute per round)
set -euo pipefail
ref=$1 new=$2 rounds=${3:-3} core=${4:-0}
runs=("explicit K10_2d_phi0.2 --case driven_a0.9_phi0.2_K10 --collisions-per-particle 100"
      "explicit K10_2d_phi0.05 --case driven_a0.9_phi0.05_K1000 --K 10 --collisions-per-particle 100"
      "explicit K10_3d_phi0.2 --case driven3d_a0.9_phi0.2_K1000 --K 10 --collisions-per-particle 100"
      "explicit K1000_2d_phi0.2 --case driven_a0.9_phi0.2_K1000 --collisions-per-particle 20 --equilibration 5"
      "explicit K1000_3d_phi0.2 --case driven3d_a0.9_phi0.2_K1000 --collisions-per-particle 10 --equilibration 5")
for c in driven_a0.9_phi0.2_K1000 driven_a0.9_phi0.2_K10000 driven_a0.9_phi0.05_K1000 \
         driven_a0.9_phi0.05_K10000 driven3d_a0.9_phi0.2_K1000 driven3d_a0.9_phi0.2_K10000; do
  runs+=("bridge $c --case $c")
done
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for r in $(seq "$rounds"); do
  for b in ref new; do
    bin=$ref; [ "$b" = new ] && bin=$new
    for spec in "${runs[@]}"; do
      read -r engine label args <<< "$spec"
      # shellcheck disable=SC2086
      line=$(taskset -c "$core" "$bin" --engine "$engine" $args | grep 'CPU time' | head -1)
      echo "$b $engine $label $line" >> "$log"
    done
  done
done
/usr/bin/python3 - "$log" <<'PY'
import re, statistics, sys
rate, kick = {}, {}
for line in open(sys.argv[1]):
    b, engine, label = line.split()[:3]
    m = re.search(r"CPU time: coll/s= *([0-9.]+) M +ns/particle-kick= *([0-9.]+)", line)
    rate.setdefault((b, engine, label), []).append(float(m.group(1)))
    kick.setdefault((b, engine, label), []).append(float(m.group(2)))
med = lambda d, k: statistics.median(d[k])
print("explicit engine, ns per particle-kick (ref -> new):")
for label in ("K1000_2d_phi0.2", "K1000_3d_phi0.2"):
    print(f"  {label:18s} {med(kick, ('ref', 'explicit', label)):6.2f} -> {med(kick, ('new', 'explicit', label)):6.2f}")
print("collisions per CPU second, medians (ref -> new, new / ref):")
for (b, engine, label) in sorted(rate):
    if b != "new": continue
    r, n = med(rate, ("ref", engine, label)), med(rate, ("new", engine, label))
    print(f"  {engine:8s} {label:30s} {r:8.4f} M -> {n:8.4f} M  {n / r:5.3f}")
print("bridge cost per collision / explicit at K = 10 (targets: 3 at K = 1000, 5 at K = 10^4), ref -> new:")
for (b, engine, label) in sorted(rate):
    if b != "new" or engine != "bridge": continue
    base = "K10_3d_phi0.2" if "3d" in label else ("K10_2d_phi0.05" if "phi0.05" in label else "K10_2d_phi0.2")
    cost = {x: med(rate, (x, "explicit", base)) / med(rate, (x, "bridge", label)) for x in ("ref", "new")}
    print(f"  {label:30s} {cost['ref']:5.2f} -> {cost['new']:5.2f}")
PY
