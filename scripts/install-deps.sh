#!/usr/bin/env bash
# Installs the Debian 12 packages fallens needs to build, test, plot and run under Slurm, and
# any further packages named as arguments (scripts/clang-tests.sh: clang).
# Idempotent: apt-get skips what is already installed. Run as root.
set -euo pipefail
PKGS=(
  "$@"
  build-essential cmake pkg-config git
  libopenmpi-dev openmpi-bin
  libhdf5-dev hdf5-tools zlib1g-dev
  libfftw3-dev libeigen3-dev libyaml-cpp-dev libcli11-dev librandom123-dev
  libgtest-dev
  python3 python3-numpy python3-h5py python3-matplotlib
  slurmctld slurmd slurm-client munge
)
missing=()
for p in "${PKGS[@]}"; do
  [[ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)" == *"install ok installed"* ]] || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: installed ${missing[*]}"
