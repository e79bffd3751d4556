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
# Augmentation (--augment): pairs at frame strides 0, 1 and 2 (13,431 training pairs) and left-right
# mirroring. Without it both branches only memorised the training places: after 2-3 epochs their
# validation errors were those of a constant prediction (σ_t 0.32 m, σ_r 0.43°) while the training
# loss kept falling. Adam lr 1e-3 for the branches (1e-4, the paper's, moved σ_t from 0.32 to only
# 0.25 m in 3 epochs, against 0.26 for 1e-3 with a lower validation loss), 3e-4 for the fusion stage.
# Epochs are what fits the 2-core budget: stage 1 took ~54 min here (the camera sets it, ~450 s per
# epoch on one thread), stage 2 ~15 min (~300 s per epoch on two).
# Usage: tools/train_shipped.sh DATA_ROOT RUNS_DIR
#   FUSION_LASER_EPOCHS (16) FUSION_CAMERA_EPOCHS (7) FUSION_FUSION_EPOCHS (3)
#   FUSION_TRAIN_DEVICE (auto: CUDA when present)  FUSION_TRAIN_CONFIG (quarter-camera; paper for the full size)
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT RUNS_DIR   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")    # paths are the caller's, resolved before the cd below
runs=$(realpath -m -- "$2")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
py=/usr/bin/python3
train=()
for s in 00 02 03 04 05 08 09; do train+=("$data/cache/$s"); done
val=("$data/cache/06")
common=(--config "${FUSION_TRAIN_CONFIG:-quarter-camera}" --train "${train[@]}" --val "${val[@]}" --device "${FUSION_TRAIN_DEVICE:-auto}" --seed 0
        --augment --strides 0 1 2)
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
stage laser "${FUSION_LASER_EPOCHS:-16}" 1 --lr 1e-3 &
laser_pid=$!
stage camera "${FUSION_CAMERA_EPOCHS:-7}" 1 --lr 1e-3 &
camera_pid=$!
wait $laser_pid
wait $camera_pid
echo "stage 1 (laser, camera): $(( $(date +%s) - start )) s"
stage fusion "${FUSION_FUSION_EPOCHS:-3}" 2 --lr 3e-4 --init-from "$runs/laser/best.pt" "$runs/camera/best.pt"
echo "stage 2 (fusion): $(( $(date +%s) - start )) s in all"

for kind in fusion laser camera; do
    $py tools/export_weights.py "$runs/$kind/best.pt" "$runs/fusion-v1-$kind.fwt" --dtype f16 \
        --golden "$runs/fusion-v1-${kind}_golden.bin" --golden-cases 2 --golden-cache "$data/cache/07"
done
