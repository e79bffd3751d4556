#!/usr/bin/env bash
# Is the fast highway read short because of the road's relief? KITTI 01 driven 1.5x faster
# (tools/speed_up_trajectory.py) as it is ("01-fast": it descends 66 m) and laid flat
# (tools/flatten_trajectory.py: "01-fast-flat", the same path on the map on level ground), both in
# the world of seed 13501 (the first held-out split's holdout-01-fast-w0, a development world),
# full-size images, 16 rings, no camera noise. On both: the shipped fusion model as the Odometer runs
# it by default ("fusion": both fallbacks, ICP refinement) and alone ("fusion_unrefined", --refine
# none), and the laser model alone ("laser_unrefined"); then
#   OUT_ROOT/highway_relief_bias.json  experiments/distance_bias.py per true-speed bin, the fusion network alone
#   OUT_ROOT/highway_relief.json       `fusion eval` t_rel of every run and the 2D oracle (tools/collect_runs.py)
# FUSION_RELIEF_WORLD: an existing sim folder of the relief world (make_kitti_split.sh's
# holdout-01-fast-w0: the same poses and seed, so the same world) instead of generating it.
# About 7 min of generation per world and 3 min of runs on 2 cores.
# Usage: experiments/highway_relief_study.sh KITTI_TRAJECTORIES_DIR OUT_ROOT
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/measurement_env.sh"
[[ $# -eq 2 ]] || measurement_env
measurement_env "$1" "$2" 01
[[ -f 01-fast.txt ]] || { py speed_up_trajectory.py "$trajectories/01.txt" 1.5 > 01-fast.txt.tmp && mv 01-fast.txt.tmp 01-fast.txt; }
[[ -f 01-fast-flat.txt ]] || { py flatten_trajectory.py 01-fast.txt > 01-fast-flat.txt.tmp && mv 01-fast-flat.txt.tmp 01-fast-flat.txt; }
sim() {   # FOLDER POSES: generated under FOLDER.tmp and renamed when whole, so a killed run is not reused
    [[ -d $1/sequences/01 ]] && return 0
    rm -rf "$1" "$1.tmp"
    "$f" sim --out "$1.tmp" --sequence 1 --seed 13501 --poses "$2" --rings 16 --camera full --noise 0 --threads 2 --quiet > /dev/null
    mv "$1.tmp" "$1"
}
if [[ -n ${FUSION_RELIEF_WORLD:-} ]]; then
    relief=$(realpath -m -- "$FUSION_RELIEF_WORLD")
    [[ -d $relief/sequences/01 && -f $relief/poses/01.txt ]] ||
        { echo "$0: FUSION_RELIEF_WORLD: $relief: expected a sim folder with sequences/01 and poses/01.txt, found none" >&2; exit 1; }
else
    sim sim-01-fast 01-fast.txt
    relief=$root/sim-01-fast
fi
sim sim-01-fast-flat 01-fast-flat.txt
mkdir -p truth
cp "$relief/poses/01.txt" truth/01-fast.txt           # `fusion eval` names a sequence after its file
cp sim-01-fast-flat/poses/01.txt truth/01-fast-flat.txt
evals=() groups=()
for m in fusion fusion_unrefined laser_unrefined; do
    pairs=() runs=()
    for s in 01-fast 01-fast-flat; do
        seq=$relief/sequences/01
        [[ $s == 01-fast-flat ]] && seq=$root/sim-01-fast-flat/sequences/01
        run=$m/$s
        mkdir -p "$m"
        case $m in
            fusion) "$f" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" \
                        --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
            fusion_unrefined) "$f" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine none ;;
            laser_unrefined) "$f" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --refine none ;;
        esac > "$run.log" 2>&1 || { cat "$run.log"; exit 1; }
        pairs+=("truth/$s.txt" "$run/poses.txt")
        [[ $m == fusion_unrefined ]] && groups+=("network alone, $s=$root/$run")
    done
    "$f" eval "${pairs[@]}" --json > "eval_$m.json"
    evals+=("$m=$root/eval_$m.json")
done
py distance_bias.py "${groups[@]}" --json highway_relief_bias.json
/usr/bin/python3 "$repo/tools/collect_runs.py" highway_relief.json \
    --command "experiments/highway_relief_study.sh KITTI_TRAJECTORIES_DIR OUT_ROOT" "${evals[@]}"
(cd "$repo/tools" && /usr/bin/python3 -c 'import json, sys; from fusionpy import doc_tables; print(doc_tables.runs(json.load(open(sys.argv[1]))))' \
    "$root/highway_relief.json")
