#!/usr/bin/env bash
# The project's main command (README): installs what it needs, builds, generates a short synthetic
# KITTI-format sequence (`fusion sim` along tools/demo_drive.py's scripted drive: turns both ways, a
# 3 s stop, speed changes up to 108 km/h, beyond the translation head, and one dropped frame; in a
# world none of the training sequences saw), checks the shipped fusion model against PyTorch on its golden frames, runs it over the
# sequence through the embedding API (`fusion run`: pre-processing, inference, pose integration,
# latency; the shipped laser and camera models as fallbacks) in fp32 and, where the CPU has
# AVX512_BF16, in bf16, and where it has AVX512-VNNI, in int8 (each frame's motion refined by ICP
# started from the network's where the two agree: the Odometer's default), then the fusion network
# alone (--refine none), the shipped laser and camera models alone and the ICP scan-matching
# baseline beside it, scores them (`fusion eval`) and writes the trajectory and per-frame plots
# (tools/plot.py), where each model and ICP can be seen deviating through the turns and the stop.
# Everything is written under out/demo/.
#   FUSION_DEMO_FRAMES  frames to generate (default 300)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

tools/install_deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc)"
fusion=build/tools/fusion
weights=weights
out=out/demo
frames=${FUSION_DEMO_FRAMES:-300}
mkdir -p "$out"

echo
echo "=== a synthetic KITTI-format sequence: $frames frames, 16 laser rings, turns, a stop, speed changes ==="
rm -rf "$out/kitti"
python3 tools/demo_drive.py "$out/demo_drive.txt" "$frames"
"$fusion" sim --out "$out/kitti" --sequence 0 --seed 7 --poses "$out/demo_drive.txt" --rings 16 --noise 0
# One frame lost on the sensor link, halfway (the pair across it spans 0.2 s).
rm -rf "$out/kitti-dropped"
python3 tools/drop_frames.py "$out/kitti" 00 "$out/kitti-dropped" --every "$frames" --first "$((frames / 2))"
seq="$out/kitti-dropped/sequences/00"
gt="$out/kitti-dropped/poses/00.txt"
# The shipped heads' range, from the file (docs/spec.md §6: lo + classes x width).
heads=$("$fusion" info "$weights/fusion-v1-fusion.fwt" --json | python3 -c "import json, sys
d = json.load(sys.stdin); t, r = d['translation'], d['rotation']
print(f\"{t['lo_m'] + t['classes'] * t['width_m']:.1f} {abs(r['lo_deg']):.1f}\")")
read -r top edge <<< "$heads"
echo "the drive reaches 108 km/h (3 m a frame, beyond the paper's 2.7 m head; the shipped heads reach $top m and ±$edge° a frame): a frame"
echo "beyond a head is flagged motion_out_of_range and integrates ICP beyond the edge or the constant"
echo "velocity; the pair across the dropped frame is estimated as one motion (frames_missing); the run"
echo "footers count both"

echo
echo "=== the shipped models ==="
"$fusion" info "$weights/fusion-v1-fusion.fwt"
echo
echo "=== engine against PyTorch on the shipped fusion model (golden frames, every kernel path of this CPU) ==="
"$fusion" golden "$weights/fusion-v1-fusion.fwt" "$weights/fusion-v1-fusion_golden.bin"

echo
echo "=== fusion run: the shipped fusion model, fp32, with ICP refinement (the default) ==="
"$fusion" run "$weights/fusion-v1-fusion.fwt" "$seq" --out "$out/run_f32" \
    --laser-fallback "$weights/fusion-v1-laser.fwt" --camera-fallback "$weights/fusion-v1-camera.fwt"
runs=(fusion="$out/run_f32" fusion_alone="$out/run_unrefined")
if "$fusion" info "$weights/fusion-v1-fusion.fwt" | grep -q "bf16 precision (AVX512_BF16): available"; then
  echo
  echo "=== the same in bf16 (AVX512_BF16) ==="
  "$fusion" run "$weights/fusion-v1-fusion.fwt" "$seq" --out "$out/run_bf16" --precision bf16 \
      --laser-fallback "$weights/fusion-v1-laser.fwt" --camera-fallback "$weights/fusion-v1-camera.fwt"
fi
if "$fusion" info "$weights/fusion-v1-fusion.fwt" | grep -q "int8 precision: avx512vnni kernels; this file is calibrated"; then
  echo
  echo "=== the same in int8 (AVX512-VNNI; the file's calibrated ranges) ==="
  "$fusion" run "$weights/fusion-v1-fusion.fwt" "$seq" --out "$out/run_int8" --precision int8 \
      --laser-fallback "$weights/fusion-v1-laser.fwt" --camera-fallback "$weights/fusion-v1-camera.fwt"
fi

echo
echo "=== the fusion network alone: its own motion, without the ICP refinement ==="
"$fusion" run "$weights/fusion-v1-fusion.fwt" "$seq" --out "$out/run_unrefined" --refine none \
    --laser-fallback "$weights/fusion-v1-laser.fwt" --camera-fallback "$weights/fusion-v1-camera.fwt"

echo
echo "=== the shipped single-sensor models alone (what fusion is compared with; the laser model with ICP refinement) ==="
"$fusion" run "$weights/fusion-v1-laser.fwt" "$seq" --out "$out/run_laser"
"$fusion" run "$weights/fusion-v1-camera.fwt" "$seq" --out "$out/run_camera"
runs+=(laser="$out/run_laser" camera="$out/run_camera")

echo
echo "=== the classical baselines: point-to-line ICP on the same laser layer, plain and gated, and gated on the terrain-free layer ==="
"$fusion" run icp "$seq" --out "$out/run_icp"
"$fusion" run icp "$seq" --out "$out/run_icp_gated" --icp-gate
"$fusion" run icp "$seq" --out "$out/run_icp_gated_terrain_free" --icp-gate --icp-scan terrain-free
runs+=(icp="$out/run_icp")

echo
echo "=== fusion eval: the shipped fusion model, then ICP; the oracle column is the floor of any planar estimator ==="
"$fusion" eval "$gt" "$out/run_f32/poses.txt"
"$fusion" eval "$gt" "$out/run_icp/poses.txt"
echo "--- ICP gated (--icp-gate) ---"
"$fusion" eval "$gt" "$out/run_icp_gated/poses.txt"
echo "--- ICP gated on the terrain-free layer (--icp-gate --icp-scan terrain-free) ---"
"$fusion" eval "$gt" "$out/run_icp_gated_terrain_free/poses.txt"
echo "--- the fusion network alone (--refine none) ---"
"$fusion" eval "$gt" "$out/run_unrefined/poses.txt"
for kind in laser camera; do
  echo "--- the shipped $kind model alone ---"
  "$fusion" eval "$gt" "$out/run_$kind/poses.txt"
done

# The result files of the docs' demo tables (docs/results/demo*.json are copies of these; then
# tools/render_docs.py): every run's `fusion eval --json` gathered, and the frames beyond the heads.
collected=()
for r in f32 bf16 int8 unrefined laser camera icp icp_gated icp_gated_terrain_free; do
  [[ -f "$out/run_$r/poses.txt" ]] || continue
  "$fusion" eval "$gt" "$out/run_$r/poses.txt" --json > "$out/run_$r/eval.json"
  name=$r
  case $r in f32) name=fusion ;; bf16|int8) name=fusion_$r ;; unrefined) name=fusion_unrefined ;; esac
  collected+=("$name=$out/run_$r/eval.json")
done
python3 tools/collect_runs.py "$out/demo_results.json" --command "tools/demo.sh" "${collected[@]}" > /dev/null
python3 tools/edge_report.py "$out/run_f32" "$out/run_unrefined" "$out/run_icp_gated" --translation-top 2.7 \
    --rotation-edge-deg 5.6 --json "$out/demo_edges.json" > /dev/null
echo
echo "=== the frames beyond the paper's heads (2.7 m, 5.6° a frame), and how each run handled them ==="
python3 tools/edge_report.py --markdown "$out/demo_edges.json"
echo "result files: $out/demo_results.json, $out/demo_edges.json"
echo
echo "=== plots ==="
/usr/bin/python3 tools/plot.py --gt "$gt" --name demo --out-dir "$out/plots" "${runs[@]}"
echo
echo "demo outputs: $out/ (sequence, poses.txt, frames.csv, summary.json per run, plots/)"
