#!/usr/bin/env bash
# The experiment's data (issue 4, README "Results"): synthetic KITTI-format sequences driven along the
# real KITTI ground-truth trajectories, and their `fusion prep` training caches.
#   train: 00 02 03 04 05 06 08 09, the first FUSION_TRAIN_FRAMES frames of each (default 700; 04
#          has 271), so that generation and CPU training fit one session;
#   test:  01 07 10, whole.
# Each sequence has its own world (seed 1000 + NN); 16 laser rings, no camera noise.
#   FUSION_SPLIT_SEQUENCES  which sequences to generate (default all eleven; "01 07 10" is enough to
#                           reproduce the README's table with the shipped weights: 8 min here)
# Usage: tools/make_kitti_split.sh KITTI_TRAJECTORIES_DIR OUT_ROOT
#   OUT_ROOT/kitti/{sequences/NN,poses/NN.txt}  the generated sequences
#   OUT_ROOT/cache/NN                          the training caches
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 KITTI_TRAJECTORIES_DIR OUT_ROOT   (e.g. ../shared/kitti-trajectories /work/data)" >&2
    exit 2
fi
trajectories=$(realpath -m -- "$1")   # paths are the caller's, resolved before the cd below
root=$(realpath -m -- "$2")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
fusion=${FUSION_BIN:-build/tools/fusion}
train_frames=${FUSION_TRAIN_FRAMES:-700}
mkdir -p "$root/poses_in" "$root/kitti" "$root/cache"

sequences=${FUSION_SPLIT_SEQUENCES:-00 01 02 03 04 05 06 07 08 09 10}
for seq in $sequences; do
    [[ $seq =~ ^(0[0-9]|10)$ ]] || { echo "$0: FUSION_SPLIT_SEQUENCES: expected KITTI sequence numbers 00..10, found '$seq'" >&2; exit 2; }
    src="$trajectories/$seq.txt"
    [[ -f "$src" ]] || { echo "$0: $src: expected a KITTI poses file, found nothing" >&2; exit 1; }
    case $seq in
        01|07|10) cp "$src" "$root/poses_in/$seq.txt" ;;
        *)        head -n "$train_frames" "$src" > "$root/poses_in/$seq.txt" ;;
    esac
    if [[ ! -f "$root/cache/$seq/meta.json" ]]; then
        start=$(date +%s)
        "$fusion" sim --out "$root/kitti" --sequence "$((10#$seq))" --seed "$((1000 + 10#$seq))" \
            --poses "$root/poses_in/$seq.txt" --rings 16 --noise 0 --quiet
        "$fusion" prep "$root/kitti/sequences/$seq" "$root/cache/$seq"
        echo "sequence $seq: $(wc -l < "$root/poses_in/$seq.txt") frames, $(( $(date +%s) - start )) s"
    fi
done
