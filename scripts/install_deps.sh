#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds against. As root it installs what is missing; otherwise
# it prints the exact apt-get line and exits non-zero. clang and libclang-rt-14-dev (libFuzzer, clang's
# sanitizer runtimes) are for scripts/fuzz.sh; the project itself builds with g++. python3-matplotlib draws the
# vector figures (scripts/figures.py).
#   scripts/install_deps.sh --slurm   instead: a single-node Slurm (controller, node daemon, client, munge) for
#                                     the optional ctest slurm_sweep (tests/slurm/slurm_sweep_test.sh)
set -euo pipefail
PACKAGES=(build-essential cmake pkg-config libeigen3-dev libopencv-dev libnlopt-cxx-dev nlohmann-json3-dev
  libcli11-dev libmatio-dev libgtest-dev libgmock-dev libbenchmark-dev libmujoco-dev libmujoco-samples
  libegl-dev libegl-mesa0 libgl1-mesa-dri libgl-dev clang-format clang libclang-rt-14-dev pybind11-dev
  python3-dev python3-numpy python3-pytest python3-matplotlib)
case "${1:-}" in
  "") ;;
  --slurm) PACKAGES=(slurmctld slurmd slurm-client munge) ;;
  *) echo "install_deps.sh: unknown option '$1' (none, or --slurm)" >&2; exit 2 ;;
esac
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[deps] all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi
echo "[deps] missing: ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "[deps] not root: run this line, then run the script again:" >&2
  echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
