#!/usr/bin/env bash
# The spread calibration of the Odometer (SpreadCalibration's defaults; docs/embedding.md): the nine
# validation worlds of tools/make_kitti_split.sh's val part (val-04, val-06, val-drive, val-highway,
# val-04-fast-w0/w1, val-04-faster-w0/w1, val-turns: the same seeds, network-size images, 1 ring;
# built here under VAL_ROOT if absent), each run by the shipped fusion model with both fallbacks, with ICP
# refinement and with --refine none, then experiments/calibrate_spreads.py over all 18 runs, and
# over FUSION_CAL_DEVELOPMENT's runs beside them, into VAL_ROOT/spread_calibration.json, and
# experiments/distance_bias.py over the 18 into VAL_ROOT/distance_bias_validation.json.
#   FUSION_CAL_DEVELOPMENT  an OUT folder of tools/evaluate_shipped.sh on the test split (development
#                           worlds: 01, 07, 10 whole, full-size images, 16 rings): its fusion/ and
#                           fusion_unrefined/ runs join the fit (the shipped fit: the validation worlds
#                           alone cover 78-89 % of other worlds' frames, docs/results.md)
#   FUSION_CAL_CHECK        an OUT folder of tools/evaluate_shipped.sh on other worlds (the first
#                           held-out split): the fit's coverage there, which it never saw, into
#                           VAL_ROOT/spread_check.json (calibrate_spreads.py --check)
#   FUSION_CAL_RECORDING    network (default) or user: record the nine worlds as a user's sensors do
#                           (full-size images, 16 rings) instead, under VAL_ROOT/user/
# On 2 cores: about 10 min of generation for the five worlds of 04, 06, the drive and 04 at 1.65x
# (the four others not timed; 9 min for all nine as a user records them), 41 s of runs.
# Usage: experiments/spread_calibration.sh KITTI_TRAJECTORIES_DIR VAL_ROOT
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/measurement_env.sh"
[[ $# -eq 2 ]] || measurement_env
measurement_env "$1" "$2" 04 06
runs_of() {   # OUT_DIR: the fusion and fusion_unrefined runs of an evaluate_shipped.sh folder
    local d=$1 r found=()
    for r in "$d"/fusion/*/ "$d"/fusion_unrefined/*/; do [[ -f $r/frames.csv ]] && found+=("${r%/}"); done
    [[ ${#found[@]} -gt 0 ]] || { echo "$0: $d: expected the fusion/ and fusion_unrefined/ runs of tools/evaluate_shipped.sh, found none" >&2; exit 1; }
    printf '%s\n' "${found[@]}"
}
development=() check=()
[[ -n ${FUSION_CAL_DEVELOPMENT:-} ]] && mapfile -t development < <(runs_of "$(realpath -m -- "$FUSION_CAL_DEVELOPMENT")")
[[ -n ${FUSION_CAL_CHECK:-} ]] && mapfile -t check < <(runs_of "$(realpath -m -- "$FUSION_CAL_CHECK")")
[[ -n ${FUSION_CAL_DEVELOPMENT:-} && ${#development[@]} -eq 0 ]] && exit 1   # runs_of failed inside < <(...)
[[ -n ${FUSION_CAL_CHECK:-} && ${#check[@]} -eq 0 ]] && exit 1
case ${FUSION_CAL_RECORDING:-network} in
    network) sensors=(--rings 1 --camera network) ;;
    user) sensors=(--rings 16 --camera full); mkdir -p user; cp -n ./*.txt user/ 2> /dev/null || true; cd user ;;
    *) echo "$0: FUSION_CAL_RECORDING: expected network or user, found '$FUSION_CAL_RECORDING'" >&2; exit 2 ;;
esac
sim() { [[ -d $1 ]] || "$f" sim --out "$1" "${@:2}" "${sensors[@]}" --noise 0 --threads 2 --quiet > /dev/null; }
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
py calibrate_spreads.py "${runs[@]}" "${development[@]}" --json spread_calibration.json
[[ ${#check[@]} -eq 0 ]] || py calibrate_spreads.py "${check[@]}" --check spread_calibration.json --json spread_check.json
# The distance bias per true speed on the same runs (docs/results.md "Distance bias").
group() { local IFS=,; echo "$*"; }
none=() icp=()   # this script's runs only (VAL_ROOT may hold others)
for r in "${runs[@]}"; do [[ $r == cal-none-* ]] && none+=("$r") || icp+=("$r"); done
py distance_bias.py "network alone=$(group "${none[@]}")" "default=$(group "${icp[@]}")" --json distance_bias_validation.json
