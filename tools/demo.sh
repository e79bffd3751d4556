#!/usr/bin/env bash
# The project's main command (README): installs what it needs, builds, and runs the engine on a
# paper-size fusion-v1 model. No trained model ships yet, so the demo exports a RANDOM-WEIGHT
# PyTorch model (tools/make_random_checkpoint.py -> tools/export_weights.py, f16 storage), checks
# the engine against PyTorch on it, and measures the per-frame latency. Its outputs mean nothing
# as odometry; it says so. Everything is written under out/demo/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)"

out=out/demo
mkdir -p "$out"
echo
echo "=== RANDOM WEIGHTS: no trained fusion-v1 model ships yet; the figures below are parity and speed only ==="
/usr/bin/python3 tools/make_random_checkpoint.py --kind fusion --config paper --seed 1 "$out/random_fusion.pt"
/usr/bin/python3 tools/export_weights.py "$out/random_fusion.pt" "$out/random_fusion.fwt" --dtype f16 \
    --golden "$out/random_fusion_golden.bin" --golden-cases 2 --seed 2
build/tools/fusion info "$out/random_fusion.fwt"
echo
echo "=== engine against PyTorch (same f16 weights, every kernel path of this CPU) ==="
build/tools/fusion golden "$out/random_fusion.fwt" "$out/random_fusion_golden.bin"
echo
echo "=== per-frame latency (both CNNs, linears, heads, decoding) ==="
FUSION_BENCH_WEIGHTS="$out/random_fusion.fwt" build/bench/fusion_bench \
    --benchmark_filter='^frame/.*threads:2' --benchmark_min_time=1 2>/dev/null
