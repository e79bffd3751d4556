#!/usr/bin/env bash
# How the shipped models (weights/) were trained, on the caches of tools/make_kitti_split.sh:
#   stage 1: CNN-Laser and CNN-Cam alone, each with its own heads, at the same time (1 torch thread
#            each: on 2 cores that beats taking turns at 2 threads);
#   stage 2: the fusion network initialised from both (--init-from) and trained end to end;
#   export:  the best validation checkpoint of each, f16, with golden vectors on two frame pairs of
#            the sequence along 07 (inputs only: the golden test checks the engine against PyTorch).
# Train on 00 02 03 04 05 08 09, validate (model selection) on 06; 01 07 10 are the test sequences
# and are never read here. Config quarter-camera (tools/train.py): the paper's network with a
# quarter of the camera channels, so that the camera trains for several epochs on a 2-core CPU.
# Usage: tools/train_shipped.sh DATA_ROOT RUNS_DIR
#   FUSION_LASER_EPOCHS (12) FUSION_CAMERA_EPOCHS (12) FUSION_FUSION_EPOCHS (8)
#   FUSION_TRAIN_DEVICE (auto: CUDA when present)
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT RUNS_DIR   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$1
runs=$2
cd "$(dirname "${BASH_SOURCE[0]}")/.."
py=/usr/bin/python3
train=()
for s in 00 02 03 04 05 08 09; do train+=("$data/cache/$s"); done
val=("$data/cache/06")
common=(--config quarter-camera --train "${train[@]}" --val "${val[@]}" --device "${FUSION_TRAIN_DEVICE:-auto}" --seed 0)
mkdir -p "$runs"

stage() {  # kind epochs threads extra...
    local kind=$1 epochs=$2 threads=$3
    shift 3
    local out="$runs/$kind"
    local resume=()
    [[ -f "$out/last.pt" ]] && resume=(--resume)
    $py tools/train.py --kind "$kind" --epochs "$epochs" --threads "$threads" --out "$out" "${resume[@]}" \
        "${common[@]}" "$@" > "$runs/$kind.log" 2>&1
}

start=$(date +%s)
stage laser "${FUSION_LASER_EPOCHS:-12}" 1 &
laser_pid=$!
stage camera "${FUSION_CAMERA_EPOCHS:-12}" 1 &
camera_pid=$!
wait $laser_pid
wait $camera_pid
echo "stage 1 (laser, camera): $(( $(date +%s) - start )) s"
stage fusion "${FUSION_FUSION_EPOCHS:-8}" 2 --init-from "$runs/laser/best.pt" "$runs/camera/best.pt"
echo "stage 2 (fusion): $(( $(date +%s) - start )) s in all"

for kind in fusion laser camera; do
    $py tools/export_weights.py "$runs/$kind/best.pt" "$runs/fusion-v1-$kind.fwt" --dtype f16 \
        --golden "$runs/fusion-v1-${kind}_golden.bin" --golden-cases 2 --golden-cache "$data/cache/07"
done
