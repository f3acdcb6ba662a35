#!/usr/bin/env bash
# Installs the Debian packages helisynth needs (idempotent) and builds Release into build/.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config
  libeigen3-dev coinor-libipopt-dev libnlopt-cxx-dev libcli11-dev nlohmann-json3-dev
  libvalijson-dev libopenblas0-serial liblapack-dev libboost-dev libssl-dev
  libgtest-dev libbenchmark-dev libxml2-utils
  python3 python3-numpy python3-scipy python3-matplotlib python3-cvxopt python3-yaml python3-sympy
  coinor-csdp sdpa
  slurm-wlm munge parallel
)
# scripts/fuzz.sh only: Debian's libFuzzer.
if [ "${1:-}" = "--fuzz" ]; then
  packages+=(clang-14 libclang-rt-14-dev)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "setup.sh: missing packages: ${missing[*]} (re-run as root, or install them)" >&2
    exit 1
  fi
  echo "setup.sh: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# CI sets HELISYNTH_WERROR=ON (.ci/run): warnings fail the build there.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHELISYNTH_WERROR="${HELISYNTH_WERROR:-OFF}" >/dev/null
cmake --build build -j "$(nproc)"
