#!/usr/bin/env bash
# The training recipe of the shipped models (weights/), on the caches of tools/make_kitti_split.sh.
# Each run trains into RUNS_DIR/<run> (its log RUNS_DIR/<run>.log); the steps, in order, with their runs:
#   first runs (laser, camera): CNN-Laser on the laser-only caches (the whole of 00 02 03 05 08 09 in
#            two worlds each, and six procedural drives) and CNN-Cam on the first 14 camera caches (the
#            segments and the two short drives), at the same time (one torch thread each: on 2 cores
#            that beats taking turns at 2 threads); the laser run is
#            36 epochs, then resumed to FUSION_LASER_EXTEND_TO (60) epochs: a warm restart (the cosine
#            schedule reshaped to span 60, so the rate comes back to 0.35x its peak and decays again);
#   camera warm start (camera_warm): CNN-Cam warm-started from the first camera run's best
#            (--warm-start) on every camera cache, the long procedural drives included (their highway
#            frames are the camera's only ones above 1.85 m/frame), FUSION_CAMERA_WARM_EPOCHS (8)
#            epochs at FUSION_CAMERA_WARM_LR (5e-4), two torch threads;
#   laser warm start (laser_warm): CNN-Laser warm-started from the first laser run's best on every
#            laser cache, FUSION_LASER_WORLDS=4's worlds w2 and w3 included (the first run reads w0 and
#            w1), FUSION_LASER_WARM_EPOCHS (20) epochs at FUSION_LASER_WARM_LR (5e-4), two torch threads;
#   fusion heads (fusion): the fusion network initialised from laser_warm's laser model and
#            camera_warm's camera model, its heads from the laser model's
#            (--heads-from laser: camera inputs weighted 0, so it starts as the laser model; that
#            initial model is a best.pt candidate too); the heads trained on the camera caches (they
#            hold scans too) with both branches frozen (--freeze-branches): the camera caches are
#            few worlds, and the laser branch must not forget the laser caches' many; epochs of
#            3000 pairs, validated on 800 evenly spaced validation pairs (the camera forward pass
#            sets the cost);
#   turn balance (laser_balanced, camera_balanced, fusion_balanced, fusion_balanced_laser): turn
#            balance from mirrored trajectories instead of mirrored pairs (train.py --mirror off):
#            CNN-Laser and CNN-Cam warm-started from laser_warm and camera_warm on their caches plus the
#            mirrored-* caches of tools/make_kitti_split.sh (each training trajectory's mirror image,
#            driven on the right in a world of its own), FUSION_BALANCED_LASER_EPOCHS (30) and
#            FUSION_BALANCED_CAMERA_EPOCHS (6) epochs at FUSION_BALANCED_LR (5e-4), at the same time
#            on one torch thread each; then the fusion heads as in the fusion heads step, on both
#            camera sets, from the two balanced models (fusion_balanced) and from the balanced laser
#            with camera_warm's camera (fusion_balanced_laser). Which of them ship is chosen on
#            validation (the comment after each step below). A mirrored pair drives on the left and
#            sweeps its laser the other way, which no recording does; a mirrored trajectory does neither
#            (tools/mirror_trajectory.py says why). FUSION_BALANCED=off skips this step and the ones
#            after it and exports laser_warm, camera_warm and fusion;
#   sharp turns (laser_turns, fusion_turns): the turns over 1°/frame, which the models read short
#            on validation and on their own training drives (docs/results.md): CNN-Laser warm-started
#            from laser_balanced on its caches plus the turns-laser-* drives of
#            tools/make_kitti_split.sh (fusion sim --drive turns), FUSION_TURNS_LASER_EPOCHS (40)
#            epochs at FUSION_TURNS_LR (2.5e-4: half the turn balance's rate, so the restart costs
#            less), two torch threads; then the fusion heads as in the fusion heads step from it and
#            camera_warm's camera, on the turn balance's camera caches plus the turns-camera-* drives
#            (fusion_turns);
#   BatchNorm re-estimation (laser_turns_bn, fusion_turns_bn): laser_turns with its BatchNorm
#            statistics re-estimated over its training caches (tools/recalibrate_batchnorm.py), and
#            the fusion heads retrained on it. FUSION_TURNS=off skips this step, the sharp turns and
#            more worlds;
#   more worlds (laser_worlds, laser_worlds_bn, fusion_worlds): more places (the sharp turns' laser
#            reads new worlds along its own training trajectories long: docs/results.md): CNN-Laser
#            warm-started from laser_turns_bn on the sharp turns' caches plus the worlds-* part of
#            tools/make_kitti_split.sh (12 more worlds of each training trajectory, 24 more drives),
#            FUSION_WORLDS_LASER_EPOCHS (45) epochs at FUSION_TURNS_LR,
#            two torch threads; its BatchNorm statistics re-estimated (laser_worlds_bn); the fusion
#            heads on it (fusion_worlds). FUSION_WORLDS=off skips it;
#   export:  the best validation checkpoint of each, f16, with golden vectors on two frame pairs of
#            the first world along 07 (inputs only: the golden test checks the engine against PyTorch);
#            the fusion and camera files calibrated for --precision int8 on training frames; into
#            RUNS_DIR/paper/ (the paper's heads);
#   extended heads: tools/train_extended.sh from RUNS_DIR/paper into RUNS_DIR: the fusion and laser
#            files' heads extended to Δd over [0, 4.0) m and Δθ over ±10°, beyond the paper's edges,
#            with the networks frozen (tools/extend_heads.py); the camera file is copied as it is.
#            RUNS_DIR/fusion-v1-*.fwt are the shipped files. FUSION_EXTEND=off ships the paper heads.
# Validation (model selection): 04 and 06 whole and a procedural drive, in worlds of their own.
# 01 07 10 are the test sequences and are never read here. The recipe (tools/train.py defaults):
# Kaiming initialisation, BatchNorm on the laser convs (folded at export), AdamW lr 1e-3 (fusion
# 3e-4), weight decay 1e-4, batch 32, 2000-pair warm-up then cosine decay, frame strides 1 and 2,
# mirroring; an "epoch" is FUSION_EPOCH_PAIRS pairs so that validation and checkpoints come often.
# Config quarter-camera: the paper's network with a quarter of the camera channels, so that the
# camera trains within a 2-core CPU budget (docs/results.md).
# Usage: tools/train_shipped.sh DATA_ROOT RUNS_DIR
#   FUSION_LASER_EPOCHS (36) FUSION_LASER_EXTEND_TO (60; 0: no extension) FUSION_CAMERA_EPOCHS (10)
#   FUSION_CAMERA_WARM_EPOCHS (8) FUSION_CAMERA_WARM_LR (5e-4) FUSION_LASER_WARM_EPOCHS (20)
#   FUSION_LASER_WARM_LR (5e-4) FUSION_FUSION_EPOCHS (8) FUSION_EPOCH_PAIRS (8000)
#   FUSION_WARM_MIRROR (on; off: camera_warm, laser_warm and fusion train without mirrored pairs — train.py --mirror)
#   FUSION_BALANCED (on) FUSION_BALANCED_LASER_EPOCHS (30) FUSION_BALANCED_CAMERA_EPOCHS (6)
#   FUSION_BALANCED_LR (5e-4) FUSION_TURNS (on) FUSION_TURNS_LASER_EPOCHS (40) FUSION_TURNS_LR (2.5e-4)
#   FUSION_WORLDS (on) FUSION_WORLDS_LASER_EPOCHS (45) FUSION_EXTEND (on)
#   FUSION_CAMERA_STOP_AFTER (0: none; N: the first camera run stops after epoch N, as an interruption
#   would, its schedule still spanning FUSION_CAMERA_EPOCHS; docs/results.md gives the shipped model's N)
#   FUSION_TRAIN_DEVICE (auto: CUDA when present)  FUSION_TRAIN_CONFIG (quarter-camera; paper for the full size)
# Interrupted? Run it again: each run resumes from its last.pt exactly.
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT RUNS_DIR   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")    # paths are the caller's, resolved before the cd below
runs=$(realpath -m -- "$2")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
py=/usr/bin/python3
source tools/cache_folders.sh   # caches PATTERN -> the cache folders matching it
laser_first="$(caches 'laser-[0-9][0-9]-w[01]') $(caches 'laser-drive-*')"   # the first laser run's 18 caches
laser_train=$(caches 'laser-*')
camera_first="$(caches 'camera-[0-9]*') $(caches 'camera-drive-*')"   # the first camera run's 14 caches
camera_train=$(caches 'camera-*')
val="$(caches 'val-0[46]') $(caches 'val-drive')"   # the training's validation loss; val-highway only scores
epoch_pairs=${FUSION_EPOCH_PAIRS:-8000}
common=(--config "${FUSION_TRAIN_CONFIG:-quarter-camera}" --val $val --device "${FUSION_TRAIN_DEVICE:-auto}"
        --seed 0 --augment --epoch-pairs "$epoch_pairs")
warm_mirror=(--mirror "${FUSION_WARM_MIRROR:-on}")
mkdir -p "$runs"

stage() {  # name epochs threads extra...   (the kind is the name up to a "_": camera_warm is a camera run)
    local name=$1 epochs=$2 threads=$3
    shift 3
    local out="$runs/$name"
    local resume=()
    [[ -f "$out/last.pt" ]] && resume=(--resume)
    $py tools/train.py --kind "${name%%_*}" --epochs "$epochs" --threads "$threads" --out "$out" "${resume[@]}" \
        "${common[@]}" "$@" >> "$runs/$name.log" 2>&1   # appended: a resumed run keeps the log of the runs before
}

start=$(date +%s)
extend_to=${FUSION_LASER_EXTEND_TO:-60}
(
  stage laser "${FUSION_LASER_EPOCHS:-36}" 1 --train $laser_first
  if [[ $extend_to != 0 ]]; then
    [[ -f "$runs/laser-first.log" ]] || cp "$runs/laser.log" "$runs/laser-first.log"
    stage laser "$extend_to" 1 --train $laser_first
  fi
) &
laser_pid=$!
camera_stop=()
[[ ${FUSION_CAMERA_STOP_AFTER:-0} != 0 ]] && camera_stop=(--stop-after-epoch "$FUSION_CAMERA_STOP_AFTER")
stage camera "${FUSION_CAMERA_EPOCHS:-10}" 1 --train $camera_first "${camera_stop[@]}" &
camera_pid=$!
wait $laser_pid
wait $camera_pid
echo "first runs (laser, camera): $(( $(date +%s) - start )) s"
warm=()
[[ -f "$runs/camera_warm/last.pt" ]] || warm=(--warm-start "$runs/camera/best.pt")
stage camera_warm "${FUSION_CAMERA_WARM_EPOCHS:-8}" 2 --train $camera_train \
    --lr "${FUSION_CAMERA_WARM_LR:-5e-4}" "${warm[@]}" "${warm_mirror[@]}"
echo "camera warm start: $(( $(date +%s) - start )) s"
warm=()
[[ -f "$runs/laser_warm/last.pt" ]] || warm=(--warm-start "$runs/laser/best.pt")
stage laser_warm "${FUSION_LASER_WARM_EPOCHS:-20}" 2 --train $laser_train \
    --lr "${FUSION_LASER_WARM_LR:-5e-4}" "${warm[@]}" "${warm_mirror[@]}"
echo "laser warm start: $(( $(date +%s) - start )) s"
stage fusion "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_train --lr 3e-4 --epoch-pairs 3000 --max-val-pairs 800 \
    --init-from "$runs/laser_warm/best.pt" "$runs/camera_warm/best.pt" --heads-from laser --freeze-branches \
    "${warm_mirror[@]}"
echo "fusion heads: $(( $(date +%s) - start )) s in all"

declare -A shipped=([fusion]=fusion [laser]=laser_warm [camera]=camera_warm)
if [[ ${FUSION_BALANCED:-on} == on ]]; then
    laser_balanced="$laser_train $(caches 'mirrored-laser-*')"
    camera_balanced="$camera_train $(caches 'mirrored-camera-*')"
    balanced=(--lr "${FUSION_BALANCED_LR:-5e-4}" --mirror off)
    warm=()
    [[ -f "$runs/laser_balanced/last.pt" ]] || warm=(--warm-start "$runs/laser_warm/best.pt")
    stage laser_balanced "${FUSION_BALANCED_LASER_EPOCHS:-30}" 1 --train $laser_balanced "${balanced[@]}" "${warm[@]}" &
    laser_pid=$!
    warm=()
    [[ -f "$runs/camera_balanced/last.pt" ]] || warm=(--warm-start "$runs/camera_warm/best.pt")
    stage camera_balanced "${FUSION_BALANCED_CAMERA_EPOCHS:-6}" 1 --train $camera_balanced "${balanced[@]}" "${warm[@]}" &
    camera_pid=$!
    wait $laser_pid
    wait $camera_pid
    echo "turn balance (laser, camera): $(( $(date +%s) - start )) s"
    stage fusion_balanced "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_balanced --lr 3e-4 --epoch-pairs 3000 \
        --max-val-pairs 800 --init-from "$runs/laser_balanced/best.pt" "$runs/camera_balanced/best.pt" \
        --heads-from laser --freeze-branches --mirror off
    stage fusion_balanced_laser "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_balanced --lr 3e-4 --epoch-pairs 3000 \
        --max-val-pairs 800 --init-from "$runs/laser_balanced/best.pt" "$runs/camera_warm/best.pt" \
        --heads-from laser --freeze-branches --mirror off
    echo "turn balance (fusion heads): $(( $(date +%s) - start )) s in all"
    # Chosen on the validation worlds (tools/evaluate_validation.sh, pooled t_rel over val-04, val-06,
    # val-drive; docs/results.md): the balanced laser, which drifts less than laser_warm; the fusion
    # heads step's model, which drifts less than fusion_balanced and fusion_balanced_laser, though both
    # are better per frame; camera_warm, which drifts less than camera_balanced.
    shipped=([fusion]=fusion [laser]=laser_balanced [camera]=camera_warm)
    if [[ ${FUSION_TURNS:-on} == on ]]; then
        warm=()
        [[ -f "$runs/laser_turns/last.pt" ]] || warm=(--warm-start "$runs/laser_balanced/best.pt")
        stage laser_turns "${FUSION_TURNS_LASER_EPOCHS:-40}" 2 --train $laser_balanced $(caches 'turns-laser-*') \
            --lr "${FUSION_TURNS_LR:-2.5e-4}" --mirror off "${warm[@]}"
        echo "sharp turns (laser): $(( $(date +%s) - start )) s"
        stage fusion_turns "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_balanced $(caches 'turns-camera-*') --lr 3e-4 \
            --epoch-pairs 3000 --max-val-pairs 800 --init-from "$runs/laser_turns/best.pt" "$runs/camera_warm/best.pt" \
            --heads-from laser --freeze-branches --mirror off
        echo "sharp turns (fusion heads): $(( $(date +%s) - start )) s in all"
        # Chosen on the validation worlds by a rule fixed before the step runs (docs/results.md): a
        # lower pooled validation t_rel for laser_turns than laser_balanced's, and for fusion_turns
        # than the fusion heads step's model, both with lower σ_r and σ_t.
        shipped=([fusion]=fusion_turns [laser]=laser_turns [camera]=camera_warm)
        # BatchNorm re-estimation: laser_turns with its BatchNorm statistics re-estimated over its
        # training caches (tools/recalibrate_batchnorm.py: the running averages left by training read
        # moving frames long), and the fusion heads retrained on it as above (fusion_turns_bn).
        [[ -f "$runs/laser_turns_bn/best.pt" ]] || { mkdir -p "$runs/laser_turns_bn";
            $py tools/recalibrate_batchnorm.py "$runs/laser_turns/best.pt" "$runs/laser_turns_bn/best.pt" \
                --train $laser_balanced $(caches 'turns-laser-*') >> "$runs/laser_turns_bn.log" 2>&1; }
        stage fusion_turns_bn "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_balanced $(caches 'turns-camera-*') --lr 3e-4 \
            --epoch-pairs 3000 --max-val-pairs 800 --init-from "$runs/laser_turns_bn/best.pt" "$runs/camera_warm/best.pt" \
            --heads-from laser --freeze-branches --mirror off
        echo "BatchNorm re-estimation (and fusion heads on it): $(( $(date +%s) - start )) s in all"
        # Chosen on validation by the same rule: laser_turns_bn's pooled t_rel beats laser_turns' (σ
        # about the same), so it is the shipped CNN-Laser (and the fusion model's laser fallback);
        # fusion_turns_bn's does not beat fusion_turns'.
        shipped=([fusion]=fusion_turns [laser]=laser_turns_bn [camera]=camera_warm)
        if [[ ${FUSION_WORLDS:-on} == on ]]; then
            # More worlds: more places. laser_worlds, warm-started from laser_turns_bn, on the sharp
            # turns' caches plus the worlds-* caches; laser_worlds_bn, its BatchNorm statistics
            # re-estimated as above; fusion_worlds, the fusion heads on it as in the fusion heads step.
            laser_worlds_train="$laser_balanced $(caches 'turns-laser-*') $(caches 'worlds-*')"
            warm=()
            [[ -f "$runs/laser_worlds/last.pt" ]] || warm=(--warm-start "$runs/laser_turns_bn/best.pt")
            stage laser_worlds "${FUSION_WORLDS_LASER_EPOCHS:-45}" 2 --train $laser_worlds_train \
                --lr "${FUSION_TURNS_LR:-2.5e-4}" --mirror off "${warm[@]}"
            [[ -f "$runs/laser_worlds_bn/best.pt" ]] || { mkdir -p "$runs/laser_worlds_bn";
                $py tools/recalibrate_batchnorm.py "$runs/laser_worlds/best.pt" "$runs/laser_worlds_bn/best.pt" \
                    --train $laser_worlds_train >> "$runs/laser_worlds_bn.log" 2>&1; }
            stage fusion_worlds "${FUSION_FUSION_EPOCHS:-8}" 2 --train $camera_balanced $(caches 'turns-camera-*') --lr 3e-4 \
                --epoch-pairs 3000 --max-val-pairs 800 --init-from "$runs/laser_worlds_bn/best.pt" "$runs/camera_warm/best.pt" \
                --heads-from laser --freeze-branches --mirror off
            echo "more worlds: $(( $(date +%s) - start )) s in all"
            # Chosen on validation by the same rule (docs/results.md): a lower pooled t_rel for
            # laser_worlds_bn than laser_turns_bn's, and for fusion_worlds than fusion_turns', both
            # with lower σ_r and σ_t.
            shipped=([fusion]=fusion_worlds [laser]=laser_worlds_bn [camera]=camera_warm)
        fi
    fi
fi

# Every file holds its translation prior (export_weights.py --translation-prior: the Δd-class histogram
# of the pairs the checkpoint trained on, at its strides) for flat-prior decoding (docs/results.md).
# The camera models are calibrated for --precision int8 (export_weights.py --calibrate: the ranges
# of their activations on 64 pairs spread over five training caches: town, a drive, highway, turns).
for kind in fusion laser camera; do export_model "$kind" "$runs/${shipped[$kind]}/best.pt" "$runs/paper"; done
echo "paper heads exported to $runs/paper: $(( $(date +%s) - start )) s in all"
# The extended heads (tools/train_extended.sh): the fusion and laser files' heads extended to 4.0 m
# and ±10° a frame, their networks and in-range thresholds kept; chosen on validation (docs/results.md,
# "Wide heads"). FUSION_EXTEND=off ships the paper heads.
case ${FUSION_EXTEND:-on} in
    on)  FUSION_EXTEND_FROM="$runs/paper" tools/train_extended.sh "$data" "$runs" ;;
    off) cp "$runs"/paper/fusion-v1-* "$runs/" ;;
    *) echo "$0: FUSION_EXTEND: expected on or off, found ${FUSION_EXTEND}" >&2; exit 2 ;;
esac
echo "shipped files in $runs: $(( $(date +%s) - start )) s in all"
