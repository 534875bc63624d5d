#!/usr/bin/env bash
# Sets up (apt), builds and runs the test suite: unit tests and the fast physics/extremes
# subsets. `scripts/run-tests.sh --all` also runs the long validation suites.
set -euo pipefail
cd "$(dirname "$0")/.."
KICKGAS_WITH_SLURM=1 ./scripts/install-deps.sh
./scripts/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
cd build
if [ "${1:-}" = "--all" ]; then
  ctest --output-on-failure -j2
else
  ctest --output-on-failure -j2 -L 'unit|fast|slurm'
fi
