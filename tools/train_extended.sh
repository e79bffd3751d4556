#!/usr/bin/env bash
# The extended heads: a fusion and a laser file with the paper's heads (FUSION_EXTEND_FROM, default
# weights/; tools/train_shipped.sh passes its own exports) with their heads extended to the wide bins (Δd over [0, 4.0) m, Δθ over ±10°, the same 1 cm and 0.1° classes) by
# tools/extend_heads.py: the networks stay frozen, every threshold of the file is kept, and only the
# new thresholds beyond each edge are learnt, on the frozen head inputs. In range the extended files
# read every pair as the shipped ones do. One command, resumable (run it again), seeds fixed. Steps,
# each in RUNS_DIR/<run> with its log RUNS_DIR/<run>.log:
#   laser_extended:   FROM/fusion-v1-laser.fwt on the paper-domain laser caches (laser, mirrored)
#                     plus the sharp turns (turns-laser) and the whole fast part (its trajectories
#                     driven 1.5-1.7 times faster reach 4 m and 10° a frame; stride-2 pairs are pairs
#                     across a dropped frame), FUSION_EXTEND_PAIRS (200000) pairs drawn from them;
#   fusion_extended:  FROM/fusion-v1-fusion.fwt on every camera cache (they hold scans too), the
#                     fast part's and the turns' included;
#   export:           RUNS_DIR/fusion-v1-{fusion,laser}.fwt in f16 with the carried translation prior,
#                     golden frames from test-07-w0 and (fusion) the int8 calibration, as
#                     tools/train_shipped.sh's, and FROM/fusion-v1-camera.fwt copied beside them with
#                     its golden frames: the camera model keeps the paper's heads (as a fallback it is
#                     not asked about a pair it reads at its edge, docs/embedding.md).
# Validation (best epoch): val-04, val-06, val-drive, val-04-faster-w0/w1 and val-turns, as
# tools/train_wide.sh's. 01 07 10 are never read but for the golden inputs.
# FUSION_EXTEND_RELIEF=on adds make_kitti_split.sh's relief part (the highway's relief at speed:
# relief-laser-* to the laser's pairs, relief-camera-* to the fusion model's) and val-relief-w0/w1
# to validation: a candidate recipe (tried, not kept), in a RUNS_DIR of its own (docs/results.md,
# "The fast highway's relief"); the shipped files are made without it.
# Data: FUSION_DATA_PARTS="laser camera mirrored turns fast val test" tools/make_kitti_split.sh ...
# Wall time on the 2-core machine: about 20 min of laser features and 14 of fusion features (the
# frozen forward passes) and 15 of training, 49 min in all.
# Usage: tools/train_extended.sh DATA_ROOT RUNS_DIR
#   FUSION_EXTEND_EPOCHS (30) FUSION_EXTEND_HIDDEN (64 new hidden units per head) FUSION_EXTEND_PAIRS (200000)
#   FUSION_EXTEND_STAGES ("laser fusion export") FUSION_EXTEND_FROM (weights) FUSION_EXTEND_RELIEF (off)
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT RUNS_DIR   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")
runs=$(realpath -m -- "$2")
from=$(realpath -m -- "${FUSION_EXTEND_FROM:-$(dirname "${BASH_SOURCE[0]}")/../weights}")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
py=/usr/bin/python3
source tools/cache_folders.sh   # caches PATTERN -> the cache folders matching it
stages=" ${FUSION_EXTEND_STAGES:-laser fusion export} "
val="$(caches 'val-0[46]') $(caches 'val-drive') $(caches 'val-04-faster-w*') $(caches 'val-turns')"
relief_laser="" relief_camera=""
case ${FUSION_EXTEND_RELIEF:-off} in
    off) ;;
    on) val="$val $(caches 'val-relief-w*')"   # each stage asks only for its own caches
        [[ $stages != *" laser "* ]] || relief_laser=$(caches 'relief-laser-*')
        [[ $stages != *" fusion "* ]] || relief_camera=$(caches 'relief-camera-*') ;;
    *) echo "$0: FUSION_EXTEND_RELIEF: expected on or off, found '$FUSION_EXTEND_RELIEF'" >&2; exit 2 ;;
esac
common=(--val $val --epochs "${FUSION_EXTEND_EPOCHS:-30}" --hidden "${FUSION_EXTEND_HIDDEN:-64}" --seed 0 --threads 2)
mkdir -p "$runs"
export PYTHONPATH=tools
start=$(date +%s)

if [[ $stages == *" laser "* ]]; then
    laser_train="$(caches 'laser-*') $(caches 'mirrored-laser-*') $(caches 'turns-laser-*')
     $(caches 'fast-laser-*') $(caches 'fast-drive-*') $(caches 'fast-turns-*')
     $(caches 'fast-mirrored-laser-*') $(caches 'fast-mirrored-drive-*') $(caches 'fast-mirrored-turns-*')
     $relief_laser"
    $py tools/extend_heads.py "$from/fusion-v1-laser.fwt" "$runs/laser_extended" --train $laser_train \
        --max-pairs "${FUSION_EXTEND_PAIRS:-200000}" "${common[@]}" >> "$runs/laser_extended.log" 2>&1
    echo "laser_extended: $(( $(date +%s) - start )) s"
fi
if [[ $stages == *" fusion "* ]]; then
    camera_train="$(caches 'camera-[0-9]*') $(caches 'camera-drive-*') $(caches 'camera-long-*') $(caches 'mirrored-camera-*')
     $(caches 'turns-camera-*') $(caches 'fast-camera-*') $relief_camera"
    $py tools/extend_heads.py "$from/fusion-v1-fusion.fwt" "$runs/fusion_extended" --train $camera_train \
        --max-pairs 0 "${common[@]}" >> "$runs/fusion_extended.log" 2>&1
    echo "fusion_extended: $(( $(date +%s) - start )) s in all"
fi
[[ $stages == *" export "* ]] || exit 0

for kind in fusion laser; do export_model "$kind" "$runs/${kind}_extended/extended.pt" "$runs"; done
if [[ $from != "$runs" ]]; then
    cp "$from/fusion-v1-camera.fwt" "$runs/fusion-v1-camera.fwt"
    cp "$from/fusion-v1-camera_golden.bin" "$runs/fusion-v1-camera_golden.bin"
fi
echo "exported $runs/fusion-v1-{fusion,laser}.fwt: $(( $(date +%s) - start )) s in all"
