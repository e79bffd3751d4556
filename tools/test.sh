#!/usr/bin/env bash
# The project's test command (README). Quick by default: installs the Debian packages, builds in
# Release and runs every ctest suite (kernels and golden parity on every kernel path this CPU has,
# the AVX2 path again under `qemu-x86_64 -cpu Haswell`, the engine cross-compiled for aarch64 and its
# tests run under qemu-aarch64, the weight-file corruption sweep, the
# exporter-to-engine parity on fresh PyTorch exports, paper size included, the Python unit tests,
# the trainer under torchrun), as many at a time as there are cores.
# --full (what .ci/run calls) adds the suite under ASan + UBSan (FUSION_SANITIZER_JOB=0 skips it)
# and the libFuzzer targets, built with clang, each run for a bounded time.
#   FUSION_FUZZ_SECONDS  seconds per fuzz target with --full (default 45; 0 skips fuzzing)
# Usage: tools/test.sh [--full]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
full=0
case "${1:-}" in
  "") ;;
  --full) full=1 ;;
  *) echo "usage: $0 [--full]   (quick: build + every ctest suite; --full: + sanitizers and fuzzers)" >&2; exit 2 ;;
esac

tools/install_deps.sh
jobs=$(nproc)

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
(cd build && ctest --output-on-failure -j"$jobs")
echo "tools/test.sh: build and Release suite passed, ${SECONDS} s since the start"
if [ "$full" = "0" ]; then
  echo "tools/test.sh: all tests passed (quick: Release suite; tools/test.sh --full adds sanitizers and fuzzers)"
  exit 0
fi

# The test suite again under AddressSanitizer + UndefinedBehaviorSanitizer (small inputs: the
# doctest suites, data and simulator included, and the shipped models' golden check through the
# `fusion` tool; not the PyTorch, qemu (Haswell, aarch64) or install tests).
if [ "${FUSION_SANITIZER_JOB:-1}" = "1" ]; then
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFUSION_SANITIZE=ON -DFUSION_BUILD_BENCH=OFF
  cmake --build build-asan -j"$jobs" --target fusion_tests fusion
  (cd build-asan && ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure -j"$jobs" -E 'python|train_smoke|train_ddp|install_example|haswell_qemu|arm64_qemu|all_tests_listed')
fi

fuzz_seconds=${FUSION_FUZZ_SECONDS:-45}
if [ "$fuzz_seconds" -gt 0 ]; then
  CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release -DFUSION_BUILD_FUZZ=ON \
      -DFUSION_BUILD_TESTS=OFF -DFUSION_BUILD_BENCH=OFF -DFUSION_BUILD_TOOLS=OFF
  cmake --build build-fuzz -j"$jobs"
  for target in build-fuzz/fuzz/fuzz_*; do
    name=$(basename "$target")
    corpus=fuzz/corpus/${name#fuzz_}
    work=$(mktemp -d)
    echo "fuzzing $name for ${fuzz_seconds}s (seed corpus $corpus)"
    "$target" -max_total_time="$fuzz_seconds" -rss_limit_mb=2048 -print_final_stats=1 "$work" "$corpus" 2>&1 | tail -n 3
    rm -rf "$work"
  done
fi
echo "tools/test.sh --full: all tests passed"
