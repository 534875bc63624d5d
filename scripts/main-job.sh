#!/usr/bin/env bash
# Sets up (apt), builds, and runs the built-in default scan on 2 ranks (configs/default.ini:
# alpha = 0.3, 0.6, 0.9 at phi = 0.2, N = 1000, two replicas each), then prints the summary
# table and writes the figures and the HTML report to results/.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p results
mpirun -np 2 --oversubscribe build/kickgas run --config configs/default.ini \
  --output results/main.h5 --overwrite --summary-json results/main.json
if [ -x analysis/figures.py ] && [ -f results/main.h5 ]; then
  /usr/bin/python3 analysis/figures.py results/main.h5 --out results/figures
  /usr/bin/python3 analysis/report.py results/main.h5 --out results/report.html
  echo "figures: results/figures/  report: results/report.html"
fi
