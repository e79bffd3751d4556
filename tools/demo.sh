#!/usr/bin/env bash
# The project's main command (README): installs what it needs, builds, generates a short synthetic
# KITTI-format sequence (`fusion sim`), exports a paper-size fusion-v1 from PyTorch, checks the
# engine against PyTorch on it, runs it over the sequence (`fusion run`: pre-processing, inference,
# pose integration, latency) in fp32 and, where the CPU has AVX512_BF16, in bf16, and scores the
# poses (`fusion eval`), beside the ICP scan-matching baseline. No trained model ships yet
# (issue 4), so the model has RANDOM weights and its trajectory means nothing; the demo says so.
# Everything is written under out/demo/.
#   FUSION_DEMO_FRAMES  frames to generate (default 150)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)"
fusion=build/tools/fusion
out=out/demo
frames=${FUSION_DEMO_FRAMES:-150}
mkdir -p "$out"

echo
echo "=== a synthetic KITTI-format sequence: $frames frames, 16 laser rings ==="
rm -rf "$out/kitti"
"$fusion" sim --out "$out/kitti" --sequence 0 --seed 7 --frames "$frames" --rings 16 --noise 0

echo
echo "=== RANDOM WEIGHTS: no trained fusion-v1 model ships yet; odometry figures below mean nothing ==="
/usr/bin/python3 tools/make_random_checkpoint.py --kind fusion --config paper --seed 1 "$out/random_fusion.pt"
/usr/bin/python3 tools/export_weights.py "$out/random_fusion.pt" "$out/random_fusion.fwt" --dtype f16 \
    --golden "$out/random_fusion_golden.bin" --golden-cases 2 --seed 2
"$fusion" info "$out/random_fusion.fwt"

echo
echo "=== engine against PyTorch (same f16 weights, every kernel path of this CPU) ==="
"$fusion" golden "$out/random_fusion.fwt" "$out/random_fusion_golden.bin"

echo
echo "=== fusion run: pre-processing + inference + pose integration, fp32 ==="
"$fusion" run "$out/random_fusion.fwt" "$out/kitti/sequences/00" --out "$out/run_f32"
if "$fusion" info "$out/random_fusion.fwt" | grep -q "bf16 precision (AVX512_BF16): available"; then
  echo
  echo "=== the same in bf16 (AVX512_BF16) ==="
  "$fusion" run "$out/random_fusion.fwt" "$out/kitti/sequences/00" --out "$out/run_bf16" --precision bf16
fi

echo
echo "=== the classical baseline: point-to-line ICP on the same laser layer ==="
"$fusion" run icp "$out/kitti/sequences/00" --out "$out/run_icp"

echo
echo "=== fusion eval: random-weight network (meaningless), then ICP; the oracle column is the floor of any planar estimator ==="
"$fusion" eval "$out/kitti/poses/00.txt" "$out/run_f32/poses.txt"
"$fusion" eval "$out/kitti/poses/00.txt" "$out/run_icp/poses.txt"
echo
echo "demo outputs: $out/ (sequence, weights, poses.txt, frames.csv, summary.json per run)"
