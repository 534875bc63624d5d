#!/bin/bash
# The measurements of docs/pair-scene.md, "Findings": run from an empty directory with KICKGAS set to
# the kickgas binary (default build/kickgas of this tree); then analysis/pair_scene.py as in the doc.
set -euo pipefail
K=${KICKGAS:-$(cd "$(dirname "$0")/../.." && pwd)/build/kickgas}
for k in 10 100; do
  nice -n 10 $K run --alpha 0,0.3,0.6 --phi 0.01,0.05 --N 500 --kicks-per-collision $k \
    --collapse-guard rotation-no-recollision --observables recollisions --equilibration 20 \
    --production 200 --batches 10 --seed 16 --quiet --output bulk_K$k.h5 --summary-json bulk_K$k.json > bulk_K$k.txt 2>&1
done
for k in 10 100; do
  nice -n 10 $K run --alpha 0 --phi 0.01,0.05 --N 500 --kicks-per-collision $k --collapse-guard rotation \
    --observables recollisions --equilibration 20 --production 200 --batches 10 --seed 16 --quiet \
    --summary-json bulk_rotation_K$k.json > /dev/null 2>&1
done
common=(--collapse-guard rotation-no-recollision --trials 400000 --batches 20 --replicas 2 --seed 16 --quiet)
for k in 10 100; do
  nice -n 10 $K pair --alpha 0,0.3,0.6 --phi 0.01,0.05 --kicks-per-collision $k "${common[@]}" \
    --overwrite --output scene_K$k.h5 --summary-json scene_K$k.json > scene_K$k.txt
  /usr/bin/python3 - $k <<'PY' > rates_K$k.txt
import json, sys
k = sys.argv[1]
for p in json.load(open(f"bulk_K{k}.json"))["points"]:
    o = p["observables"]
    print(f"{p['alpha']:g} {p['phi']:g}", o["omega_over_omegaE"]["mean"] * (1 - o["R0"]["mean"]))
PY
  while read a phi rate; do
    nice -n 10 $K pair --alpha $a --phi $phi --kicks-per-collision $k "${common[@]}" --interruption-rate $rate \
      --overwrite --output scene_rate_K${k}_a${a}_p${phi}.h5 --summary-json scene_rate_K${k}_a${a}_p${phi}.json > /dev/null
  done < rates_K$k.txt
done
# alpha and K scan at phi = 0.05 and 0.01, and the two rotation rules at alpha = 0.
for phi in 0.01 0.05; do
  nice -n 10 $K pair --alpha 0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9 --phi $phi --kicks-per-collision 1 --collapse-guard rotation-no-recollision --trials 100000 --batches 10 --seed 17 --quiet --overwrite --output scan_K1_p$phi.h5 > /dev/null
  for k in 3 10 30 100 300 1000; do
    nice -n 10 $K pair --alpha 0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9 --phi $phi --kicks-per-collision $k --collapse-guard rotation-no-recollision --trials 100000 --batches 10 --seed 17 --quiet --overwrite --output scan_K${k}_p$phi.h5 > /dev/null
  done
  for g in rotation rotation-no-recollision none; do
    for k in 1 10 100 1000; do
      nice -n 10 $K pair --alpha 0 --phi $phi --kicks-per-collision $k --collapse-guard $g --trials 200000 --batches 10 --seed 18 --quiet --summary-json guard_${g}_K${k}_p$phi.json > /dev/null
    done
  done
done
for r in 0.1 0.3 1 3; do
  nice -n 10 $K pair --alpha 0.3,0.6 --phi 0.05 --kicks-per-collision 10 --collapse-guard rotation-no-recollision --trials 200000 --batches 10 --interruption-rate $r --quiet --summary-json rate_scan_$r.json > /dev/null
done
for k in 10 100; do
  nice -n 10 $K pair --alpha 0,0.3,0.6 --phi 0.01,0.05 --kicks-per-collision $k "${common[@]}" \
    --interruption speed-clock --summary-json speed_K$k.json --output speed_K$k.h5 > /dev/null
done
