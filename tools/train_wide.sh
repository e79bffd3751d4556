#!/usr/bin/env bash
# The wide heads (train.py --heads wide: Δd over [0, 4.0) m, Δθ over ±10°, at the paper's 1 cm and
# 0.1° bins), fine-tuned from the shipped fusion-v1 files in weights/, on the caches of
# tools/make_kitti_split.sh. One command, resumable (run it again: each run resumes from its last.pt),
# seeds fixed. The steps, each in RUNS_DIR/<run> with its log RUNS_DIR/<run>.log:
#   import:      the paper-head laser file inside weights/fusion-v1-laser.fwt (tools/paper_heads.py: the
#                shipped files have extended heads, whose extension this recipe replaces) and
#                weights/fusion-v1-camera.fwt back into checkpoints
#                (tools/import_weights.py): the laser with its heads widened (each threshold of the
#                file kept, the new ones beyond each edge extrapolated), the camera as it is. The
#                files hold the folded network, so the laser trains without BatchNorm and without
#                the difference input (--laser-batchnorm off --laser-difference-gain 0: the same
#                function class);
#   laser_wide:  CNN-Laser warm-started from the import on every laser-only cache (laser, mirrored,
#                turns, worlds and fast parts: the fast part's trajectories driven 1.5-1.7 times faster
#                reach 4 m and 10° a frame, and strides 1 and 2 are pairs across a dropped frame; the
#                mirrored caches and the fast part's mirror images balance left and right turns, as
#                --mirror off needs: the training trajectories turn more one way than the other),
#                FUSION_WIDE_LASER_EPOCHS (40) epochs of 8000 pairs at FUSION_WIDE_LR (2.5e-4), two
#                torch threads, --mirror off (the turn balance comes with the warm start); with
#                FUSION_WIDE_LASER_BRANCH=frozen the convolutions and their fc keep the shipped file's
#                weights and only the two heads train (--freeze-branches): the city features stay;
#   fusion_wide: the fusion heads as train_shipped.sh trains them (branches frozen, heads from the
#                laser model's), from laser_wide and the imported camera, on the camera,
#                mirrored-camera, turns-camera and fast-camera caches (with their mirror images), FUSION_FUSION_EPOCHS (8) epochs of 3000 pairs at lr 3e-4;
#   export:      RUNS_DIR/fusion-v1-{fusion,laser}.fwt in f16 with their translation priors, golden
#                frames from test-07-w0 and (fusion) the int8 calibration, as train_shipped.sh's.
#                The camera model stays weights/fusion-v1-camera.fwt (the paper's heads): as a fallback
#                it is not asked about a pair it reads at its edge (docs/embedding.md).
# Validation (model selection, train.py's best.pt): val-04, val-06, val-drive, and the wide heads'
# domain: val-04-faster-w0/w1 (04 driven 2.4 times faster, 3.5 m/frame) and val-turns. 01 07 10 are
# never read but for the golden inputs.
# Data: FUSION_DATA_PARTS="laser camera mirrored turns worlds fast val test" tools/make_kitti_split.sh
# ("mirrored" and "fast" after "laser" and "camera"; on two cores about 8 min for the fast part's
# laser-only caches and 45 min for its images, measured beside a training run).
# Usage: tools/train_wide.sh DATA_ROOT RUNS_DIR
#   FUSION_WIDE_LASER_EPOCHS (40) FUSION_WIDE_LR (2.5e-4) FUSION_WIDE_LASER_BRANCH (train | frozen)
#   FUSION_FUSION_EPOCHS (8) FUSION_EPOCH_PAIRS (8000)
#   FUSION_WIDE_STAGES ("laser fusion export": the steps to run now; e.g. "laser" while the caches with
#   images are still being made, then "fusion export")
#   FUSION_TRAIN_DEVICE (auto: CUDA when present)
#   FUSION_WIDE_SCAN (layer | terrain-free: every training and validation cache is its tf- cache, the
#   terrain-free layers of tools/make_kitti_split.sh's FUSION_SCAN=terrain-free: networks that read
#   the terrain-free layer, to run with fusion run --network-scan terrain-free)
#   FUSION_WIDE_WORLDS (on | off: without the worlds part's caches)
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT RUNS_DIR   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")
runs=$(realpath -m -- "$2")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
py=/usr/bin/python3
source tools/cache_folders.sh   # caches PATTERN -> the cache folders matching it
case ${FUSION_WIDE_SCAN:-layer} in
    layer) p= ;;
    terrain-free) p=tf- ;;
    *) echo "$0: FUSION_WIDE_SCAN: expected layer or terrain-free, found '$FUSION_WIDE_SCAN'" >&2; exit 2 ;;
esac
case ${FUSION_WIDE_WORLDS:-on} in
    on) worlds="$(caches "${p}worlds-*")" ;;
    off) worlds= ;;
    *) echo "$0: FUSION_WIDE_WORLDS: expected on or off, found '$FUSION_WIDE_WORLDS'" >&2; exit 2 ;;
esac
laser_train="$(caches "${p}laser-*") $(caches "${p}mirrored-laser-*") $(caches "${p}turns-laser-*") $worlds
 $(caches "${p}fast-laser-*") $(caches "${p}fast-drive-*") $(caches "${p}fast-turns-*")
 $(caches "${p}fast-mirrored-laser-*") $(caches "${p}fast-mirrored-drive-*") $(caches "${p}fast-mirrored-turns-*")"
stages=" ${FUSION_WIDE_STAGES:-laser fusion export} "
val="$(caches "${p}val-0[46]") $(caches "${p}val-drive") $(caches "${p}val-04-faster-w*") $(caches "${p}val-turns")"
wide=(--config quarter-camera --heads wide --laser-batchnorm off --laser-difference-gain 0 --val $val
      --device "${FUSION_TRAIN_DEVICE:-auto}" --seed 0 --augment --mirror off)
mkdir -p "$runs"

stage() {  # name epochs threads extra...   (the kind is the name up to a "_")
    local name=$1 epochs=$2 threads=$3
    shift 3
    local resume=()
    [[ -f "$runs/$name/last.pt" ]] && resume=(--resume)
    $py tools/train.py --kind "${name%%_*}" --epochs "$epochs" --threads "$threads" --out "$runs/$name" "${resume[@]}" \
        "${wide[@]}" "$@" >> "$runs/$name.log" 2>&1
}

start=$(date +%s)
export PYTHONPATH=tools
[[ -f "$runs/v1-laser-paper.fwt" ]] || $py tools/paper_heads.py weights/fusion-v1-laser.fwt "$runs/v1-laser-paper.fwt"
[[ -f "$runs/v1-laser-wide.pt" ]] || $py tools/import_weights.py "$runs/v1-laser-paper.fwt" "$runs/v1-laser-wide.pt" --heads wide
[[ -f "$runs/v1-camera.pt" ]] || $py tools/import_weights.py weights/fusion-v1-camera.fwt "$runs/v1-camera.pt"
warm=()
[[ -f "$runs/laser_wide/last.pt" ]] || warm=(--warm-start "$runs/v1-laser-wide.pt")
case "${FUSION_WIDE_LASER_BRANCH:-train}" in
    train) ;;
    frozen) warm+=(--freeze-branches) ;;
    *) echo "$0: FUSION_WIDE_LASER_BRANCH: expected train or frozen, found ${FUSION_WIDE_LASER_BRANCH}" >&2; exit 2 ;;
esac
if [[ $stages == *" laser "* ]]; then
    stage laser_wide "${FUSION_WIDE_LASER_EPOCHS:-40}" 2 --train $laser_train --lr "${FUSION_WIDE_LR:-2.5e-4}" \
        --epoch-pairs "${FUSION_EPOCH_PAIRS:-8000}" "${warm[@]}"
    echo "laser_wide: $(( $(date +%s) - start )) s"
fi
if [[ $stages == *" fusion "* ]]; then
    camera_train="$(caches "${p}camera-[0-9]*") $(caches "${p}camera-drive-*") $(caches "${p}camera-long-*") $(caches "${p}mirrored-camera-*")
     $(caches "${p}turns-camera-*") $(caches "${p}fast-camera-*") $(caches "${p}fast-mirrored-camera-*")"
    stage fusion_wide "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_train --lr 3e-4 --epoch-pairs 3000 --max-val-pairs 800 \
        --init-from "$runs/laser_wide/best.pt" "$runs/v1-camera.pt" --heads-from laser --freeze-branches
    echo "fusion_wide: $(( $(date +%s) - start )) s in all"
fi
[[ $stages == *" export "* ]] || exit 0

calibration_prefix=$p   # int8 calibrated on the input the model reads
for kind in fusion laser; do export_model "$kind" "$runs/${kind}_wide/best.pt" "$runs"; done
echo "exported $runs/fusion-v1-{fusion,laser}.fwt: $(( $(date +%s) - start )) s in all"
