#!/usr/bin/env bash
# Installs the Debian packages helisynth needs (idempotent), configures Release in build/ and
# builds what was asked for:
#   bash scripts/setup.sh            the helisynth binary only (scripts/run-default.sh)
#   bash scripts/setup.sh --tests    also the test suite's packages and programs (scripts/test.sh)
#   bash scripts/setup.sh --bench    also Google Benchmark and the bench/ programs
#   bash scripts/setup.sh --fuzz     also clang-14 and Debian's libFuzzer (scripts/fuzz.sh)
# Options combine. The Release binary is linked statically (HELISYNTH_STATIC, cmake/static.cmake);
# -DHELISYNTH_STATIC=OFF at configure time gives the dynamic development build.
set -euo pipefail
cd "$(dirname "$0")/.."

tests=OFF bench=OFF fuzz=OFF
for arg in "$@"; do
  case "$arg" in
    --tests) tests=ON ;;
    --bench) bench=ON ;;
    --fuzz) fuzz=ON ;;
    *) echo "setup.sh: unknown option $arg (--tests, --bench, --fuzz)" >&2; exit 2 ;;
  esac
done

# The binary: compiler, headers, and the static archives the release binary links
# (libipopt.a, MUMPS seq with its Scotch ordering, OpenBLAS's libopenblas.a, libgfortran.a,
# libcrypto.a); help2man writes the man page of the Debian package.
packages=(
  build-essential cmake pkg-config
  libeigen3-dev coinor-libipopt-dev libmumps-seq-dev libscotch-dev libnlopt-cxx-dev libcli11-dev
  nlohmann-json3-dev libvalijson-dev libopenblas0-serial libopenblas-serial-dev liblapack-dev
  libgfortran-12-dev libboost-dev libssl-dev help2man
)
if [ "$tests" = ON ]; then
  packages+=(
    libgtest-dev libxml2-utils curl ca-certificates file
    python3 python3-numpy python3-scipy python3-matplotlib python3-cvxopt python3-yaml python3-sympy
    coinor-csdp sdpa
    slurm-wlm munge parallel
  )
fi
if [ "$bench" = ON ]; then
  packages+=(libbenchmark-dev)
fi
if [ "$fuzz" = ON ]; then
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

# CI sets HELISYNTH_WERROR=ON (.ci/run): warnings fail the build there. An existing build/ keeps
# its tests and benchmarks unless this run asks for them; a first configure has only what is asked.
flags=(-DCMAKE_BUILD_TYPE=Release -DHELISYNTH_WERROR="${HELISYNTH_WERROR:-OFF}")
if [ "$tests" = ON ] || [ ! -f build/CMakeCache.txt ]; then
  flags+=(-DBUILD_TESTING="$tests")
fi
if [ "$bench" = ON ] || [ ! -f build/CMakeCache.txt ]; then
  flags+=(-DHELISYNTH_BUILD_BENCH="$bench")
fi
cmake -S . -B build "${flags[@]}" >/dev/null
if [ "$tests" = ON ] || [ "$bench" = ON ]; then
  cmake --build build -j "$(nproc)"
else
  cmake --build build -j "$(nproc)" --target helisynth
fi
