#!/usr/bin/env bash
# Installs the Debian packages efio needs (only those missing), then configures and builds
# one CMake preset (default: release). Used by the two README commands and by CI.
#   scripts/bootstrap.sh [release|debug|asan|deps]   (deps: the packages only)
set -euo pipefail
preset=${1:-release}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(build-essential cmake ninja-build pkg-config python3
          libeigen3-dev libceres-dev libopencv-dev libyaml-cpp-dev libpng-dev libjpeg-dev
          catch2 libbenchmark-dev libusb-1.0-0-dev librosbag-storage-dev
          libflatbuffers-dev flatbuffers-compiler liblz4-dev libzstd-dev libsqlite3-dev
          libhdf5-dev hdf5-filter-plugin hdf5-filter-plugin-blosc-serial ccache)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "efio: installing missing packages: ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

[ "$preset" = deps ] && exit 0

cd "$root"
# ccache: a machine that keeps its cache rebuilds only what changed, from any checkout
# (paths relative to the checkout, the working directory left out of the hash).
launcher=()
if command -v ccache > /dev/null; then
  export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
# Debian's python first: the rosbag CMake config runs python helpers (docs/build-notes).
PATH=/usr/bin:$PATH cmake --preset "$preset" "${launcher[@]}" > /dev/null
PATH=/usr/bin:$PATH cmake --build --preset "$preset" -j "$(nproc)"
