#!/usr/bin/env bash
# The spread calibration of the Odometer (SpreadCalibration's defaults; docs/embedding.md): the nine
# validation worlds of tools/make_kitti_split.sh's val part (val-04, val-06, val-drive, val-highway,
# val-04-fast-w0/w1, val-04-faster-w0/w1, val-turns: the same seeds, network-size images, 1 ring;
# built here under VAL_ROOT if absent), each run by the shipped fusion model with both fallbacks, with ICP
# refinement and with --refine none, then experiments/calibrate_spreads.py over all 18 runs into
# VAL_ROOT/spread_calibration.json, and experiments/distance_bias.py over them into
# VAL_ROOT/distance_bias_validation.json. On 2 cores: about 10 min of generation for the five worlds
# of 04, 06, the drive and 04 at 1.65x (the four others not timed), 41 s of runs.
# Usage: experiments/spread_calibration.sh KITTI_TRAJECTORIES_DIR VAL_ROOT
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/measurement_env.sh"
[[ $# -eq 2 ]] || measurement_env
measurement_env "$1" "$2" 04 06
sim() { [[ -d $1 ]] || "$f" sim --out "$1" "${@:2}" --rings 1 --camera network --noise 0 --threads 2 --quiet > /dev/null; }
for s in 04 06; do sim "val-$s" --sequence "$((10#$s))" --seed "$((5000 + 10#$s))" --poses "$trajectories/$s.txt"; done
sim val-drive --sequence 70 --seed 5100 --frames 1000
if [[ ! -f val-highway.txt ]]; then   # make_kitti_split.sh's window of a procedural drive (city speeds)
    rm -rf val-highway-poses
    "$f" sim --out val-highway-poses --sequence 71 --seed 5200 --frames 2500 --count 1 --camera none --rings 1 --quiet > /dev/null
    py drive_window.py val-highway-poses/poses/71.txt 750 > val-highway.txt.tmp && mv val-highway.txt.tmp val-highway.txt
    rm -rf val-highway-poses
fi
sim val-highway --sequence 71 --seed 5201 --poses val-highway.txt
[[ -f val-04-fast.txt ]] || py speed_up_trajectory.py "$trajectories/04.txt" 1.65 > val-04-fast.txt
for v in 0 1; do sim "val-04-fast-w$v" --sequence 4 --seed "$((5304 + 100 * v))" --poses val-04-fast.txt; done
[[ -f val-04-faster.txt ]] || py speed_up_trajectory.py "$trajectories/04.txt" 2.4 > val-04-faster.txt
for v in 0 1; do sim "val-04-faster-w$v" --sequence 4 --seed "$((5504 + 100 * v))" --poses val-04-faster.txt; done
sim val-turns --sequence 72 --seed 5600 --frames 500 --drive turns
runs=()
for v in val-04 val-06 val-drive val-highway val-04-fast-w0 val-04-fast-w1 val-04-faster-w0 val-04-faster-w1 val-turns; do
    for r in icp none; do
        "$f" run "$w/fusion-v1-fusion.fwt" "$(ls -d "$v"/sequences/*)" --out "cal-$r-$v" --refine "$r" \
            --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" > /dev/null 2>&1
        runs+=("cal-$r-$v")
    done
done
py calibrate_spreads.py "${runs[@]}" --json spread_calibration.json
# The distance bias per true speed on the same runs (docs/results.md "Distance bias").
group() { local IFS=,; echo "$*"; }
none=() icp=()   # this script's runs only (VAL_ROOT may hold others)
for r in "${runs[@]}"; do [[ $r == cal-none-* ]] && none+=("$r") || icp+=("$r"); done
py distance_bias.py "network alone=$(group "${none[@]}")" "default=$(group "${icp[@]}")" --json distance_bias_validation.json
