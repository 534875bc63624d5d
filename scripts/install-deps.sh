#!/usr/bin/env bash
# Installs everything kickgas needs to build, test, run and analyse on Debian 12, as root.
# Idempotent: when every package is already present it returns in well under a second.
set -euo pipefail
packages=(
  build-essential cmake git pkg-config
  openmpi-bin libopenmpi-dev
  libhdf5-openmpi-dev hdf5-tools
  libeigen3-dev libboost-program-options-dev
  libgtest-dev librandom123-dev nlohmann-json3-dev
  python3-h5py python3-numpy python3-matplotlib
  python3-mdanalysis ffmpeg
)
if [ "${KICKGAS_WITH_SLURM:-0}" = 1 ]; then
  packages+=(slurm-wlm munge)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages (${missing[*]}); run as root or install them yourself" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
