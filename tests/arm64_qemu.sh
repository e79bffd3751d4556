#!/usr/bin/env bash
# The aarch64 kernel path (src/kernels/kernels_neon64.cpp) on an x86-64 machine: the engine alone
# (FUSION_ENGINE_ONLY) cross-compiled with Debian's aarch64-linux-gnu toolchain
# (cmake/aarch64-linux-gnu.cmake) in a build folder of its own, then its test suites
# (tests/engine_tests.cmake: kernels against the naive references, CPU detection, worker pool, weight
# file, golden parity on tests/golden, the odometer layer) run by ctest under qemu-aarch64. Exits 77 (skipped) without the cross compiler or
# qemu-aarch64 (tools/install_deps.sh installs both).
#   FUSION_ARM64_JOBS  parallel compile and test jobs (default: the number of cores)
# Usage: tests/arm64_qemu.sh [BUILD_DIR]   (default: build-arm64 in the source tree)
set -euo pipefail
src="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build=${1:-$src/build-arm64}
for tool in aarch64-linux-gnu-g++ qemu-aarch64; do
  if ! command -v "$tool" > /dev/null; then
    echo "arm64_qemu: skipped: $tool not found (apt-get install crossbuild-essential-arm64 qemu-user)"
    exit 77
  fi
done
jobs=${FUSION_ARM64_JOBS:-$(nproc)}
start=$SECONDS
mkdir -p "$build"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_TOOLCHAIN_FILE="$src/cmake/aarch64-linux-gnu.cmake" \
      -DFUSION_ENGINE_ONLY=ON > "$build/configure.log" 2>&1 || { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j"$jobs"
file "$build/tests/fusion_tests" 2> /dev/null || true
built=$SECONDS
(cd "$build" && ctest --output-on-failure -j"$jobs")
echo "arm64_qemu: aarch64 build $((built - start)) s, tests under qemu-aarch64 $((SECONDS - built)) s"
