#!/usr/bin/env bash
# The README's results table: the shipped models and the ICP baseline over the test sequences
# (generated along KITTI 01, 07, 10 by tools/make_kitti_split.sh), scored by `fusion eval`.
#   OUT/<model>/<seq>/   `fusion run` outputs (poses.txt, frames.csv, summary.json)
#   OUT/eval_<model>.json `fusion eval --json` over the three sequences (per sequence and pooled)
#   OUT/results.md       the table (tools/results_table.py), OUT/plots/ the figures (tools/plot.py)
# Models: fusion (with the laser and camera models as fallbacks; on these clean sequences every
# frame is a fusion frame except where the laser layer sees too little on 01), the same in bf16 (where
# the CPU has AVX512_BF16), laser, camera, icp.
# Usage: tools/evaluate_shipped.sh WEIGHTS_DIR DATA_ROOT OUT
set -euo pipefail
if [[ $# -ne 3 ]]; then
    echo "usage: $0 WEIGHTS_DIR DATA_ROOT OUT   (e.g. weights /work/data out/results)" >&2
    exit 2
fi
w=$(realpath -m -- "$1")       # paths are the caller's, resolved before the cd below
data=$(realpath -m -- "$2")
out=$(realpath -m -- "$3")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
fusion=${FUSION_BIN:-build/tools/fusion}
mkdir -p "$out"
models=(fusion laser camera icp)
if "$fusion" info "$w/fusion-v1-fusion.fwt" | grep -q "bf16 precision (AVX512_BF16): available"; then
    models+=(fusion_bf16)
fi
for m in "${models[@]}"; do
    for s in 01 07 10; do
        seq="$data/kitti/sequences/$s"
        run="$out/$m/$s"
        mkdir -p "$out/$m"
        case $m in
            fusion)      "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" \
                             --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            fusion_bf16) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --precision bf16 \
                             --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            laser|camera) "$fusion" run "$w/fusion-v1-$m.fwt" "$seq" --out "$run" ;;
            icp)         "$fusion" run icp "$seq" --out "$run" ;;
        esac > "$run.log" 2>&1 || { cat "$run.log"; exit 1; }
        tail -n 4 "$run.log" | head -n 3
    done
    pairs=()
    for s in 01 07 10; do pairs+=("$data/kitti/poses/$s.txt" "$out/$m/$s/poses.txt"); done
    "$fusion" eval "${pairs[@]}" --json > "$out/eval_$m.json"
done
/usr/bin/python3 tools/results_table.py "$out" "${models[@]}" | tee "$out/results.md"

# Kernel paths: the fusion model on 07 again on the AVX2 path, against the default path's frames.csv.
FUSION_ISA=avx2 "$fusion" run "$w/fusion-v1-fusion.fwt" "$data/kitti/sequences/07" --out "$out/fusion_avx2/07" \
    > "$out/fusion_avx2_07.log" 2>&1 || { cat "$out/fusion_avx2_07.log"; exit 1; }
/usr/bin/python3 - "$out/fusion/07/frames.csv" "$out/fusion_avx2/07/frames.csv" <<'PY' | tee "$out/isa_difference.txt"
import csv, math, sys
a, b = ([r for r in csv.DictReader(open(p))] for p in sys.argv[1:3])
for col, unit, scale in (("delta_d_soft", "m", 1.0), ("delta_theta_soft", "deg", 180 / math.pi),
                         ("delta_d_hard", "m", 1.0), ("delta_theta_hard", "deg", 180 / math.pi)):
    d = [abs(float(x[col]) - float(y[col])) * scale for x, y in zip(a, b)]
    print(f"{col}: max |default path - avx2| = {max(d):.3g} {unit}, frames differing: {sum(v > 0 for v in d)} of {len(d)}")
PY
"$fusion" eval "$data/kitti/poses/07.txt" "$out/fusion_avx2/07/poses.txt" | tail -n 2
for s in 07 10; do
    /usr/bin/python3 tools/plot.py --gt "$data/kitti/poses/$s.txt" --name "$s" --out-dir "$out/plots" \
        fusion="$out/fusion/$s" laser="$out/laser/$s" camera="$out/camera/$s" icp="$out/icp/$s"
done
/usr/bin/python3 tools/plot.py --gt "$data/kitti/poses/01.txt" --name 01 --out-dir "$out/plots" fusion="$out/fusion/01"
