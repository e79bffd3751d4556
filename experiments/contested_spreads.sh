#!/usr/bin/env bash
# Contested frames' spreads (SpreadCalibration::contested_share, docs/embedding.md): the Odometer's
# default (the fusion model, both fallbacks, ICP refinement) with the share at 0 (the calibrated
# spreads alone) and at its default 0.5, on the validation worlds of tools/make_kitti_split.sh's
# val part and on the development worlds of its test, holdout and fresh parts (those under
# DATA_ROOT); each run's ±2σ coverage by tools/edge_report.py, summed per group by
# experiments/contested_coverage.py into OUT_ROOT/contested_spreads.json. The share changes no
# motion: the script checks that both runs of a world wrote the same poses.
#   OUT_ROOT/share-<S>/<split>/<name>/   `fusion run` outputs
# On 2 cores: about 10 s a world and share (31 worlds with every part).
# Usage: experiments/contested_spreads.sh DATA_ROOT OUT_ROOT
set -euo pipefail
if [[ $# -ne 2 ]]; then
    echo "usage: $0 DATA_ROOT OUT_ROOT   (DATA_ROOT as given to tools/make_kitti_split.sh)" >&2
    exit 2
fi
data=$(realpath -m -- "$1")
root=$(realpath -m -- "$2")
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
f=$(realpath -m -- "${FUSION_BIN:-$repo/build/tools/fusion}")
w=$repo/weights
mkdir -p "$root"
cd "$root"
worlds=()   # split/name
for v in val-04 val-06 val-drive val-highway val-04-fast-w0 val-04-fast-w1 val-04-faster-w0 val-04-faster-w1 \
         val-turns val-relief-w0 val-relief-w1; do
    [[ -d $data/sim/$v ]] && worlds+=("validation/$v")
done
for split in test holdout fresh; do
    for d in "$data"/sim/"$split"-*-w?; do [[ -d $d ]] && worlds+=("$split/$(basename "$d")"); done
done
[[ ${#worlds[@]} -gt 0 ]] || { echo "$0: $data/sim: expected the val, test, holdout or fresh worlds of tools/make_kitti_split.sh, found none" >&2; exit 1; }
for share in 0 0.5; do
    for x in "${worlds[@]}"; do
        run=share-$share/$x
        [[ -f $run/summary.json ]] && continue
        seq=$(echo "$data/sim/${x#*/}/sequences/"*)
        mkdir -p "$(dirname "$run")"
        "$f" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --contested-share "$share" \
            --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" > "$run.log" 2>&1 ||
            { cat "$run.log"; exit 1; }
    done
    (cd "share-$share" && PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/tools/edge_report.py" "${worlds[@]}" \
        --json "$root/edges_share_$share.json" > /dev/null)
done
for x in "${worlds[@]}"; do
    cmp -s "share-0/$x/poses.txt" "share-0.5/$x/poses.txt" ||
        { echo "$0: $x: expected the same poses with either share, found them different" >&2; exit 1; }
done
PYTHONPATH="$repo/tools" /usr/bin/python3 "$repo/experiments/contested_coverage.py" edges_share_0.json edges_share_0.5.json \
    --command "experiments/contested_spreads.sh DATA_ROOT OUT_ROOT" --json contested_spreads.json
