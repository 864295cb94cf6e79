#!/usr/bin/env bash
# Cross-compiles the header-only core's unit tests and the motion-compensation and frontend
# stage benchmarks for 64-bit ARM (Debian's g++-aarch64-linux-gnu, arm64 packages by
# multiarch) and runs them under qemu-user. Installs what it needs (apt-get; root or sudo).
#   scripts/aarch64.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
packages=(g++-aarch64-linux-gnu qemu-user cmake ninja-build libeigen3-dev catch2
          libopencv-core-dev:arm64 libopencv-imgproc-dev:arm64 libbenchmark-dev:arm64
          libopencv-video-dev libopencv-features2d-dev libopencv-video406:arm64 libopencv-features2d406:arm64)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  dpkg --print-foreign-architectures | grep -qx arm64 || $sudo dpkg --add-architecture arm64
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build=build/aarch64
cmake -S tests/aarch64 -B "$build" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$root/cmake/toolchains/aarch64-linux-gnu.cmake" > /dev/null
cmake --build "$build" -j "$(nproc)"
readelf -h "$build/efio_core_tests" | grep -q "AArch64" || { echo "not an aarch64 binary"; exit 1; }
ctest --test-dir "$build" -j "$(nproc)" --output-on-failure
# The benchmarks run too (briefly: under emulation their times say nothing about a real board).
qemu-aarch64 -L /usr/aarch64-linux-gnu "$build/efio_bench_motion_compensation" \
  --benchmark_filter='/15000$' --benchmark_min_time=0.01
qemu-aarch64 -L /usr/aarch64-linux-gnu "$build/efio_bench_frontend_stages" --benchmark_min_time=0.01
