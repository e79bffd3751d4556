#!/usr/bin/env bash
# How many filled layer bins the laser path needs (OdometerConfig::min_laser_bins; docs/embedding.md):
# KITTI 07's development world of experiments/edges_development.sh (run it first, into the same DEV_ROOT)
# with every scan thinned (experiments/damage_scans.py thin --keep F, seed 2),
# and the validation highway val-04-fast-wW of tools/make_kitti_split.sh (04 at 1.65x, seeds 5304 +
# 100 w, network-size images, 1 ring: rebuilt here if absent), each run by the shipped fusion model
# with both fallbacks at MIN_BINS 1 and at the default, beside the camera model alone on the
# unthinned 07. Writes DEV_ROOT/layer_bins_study.json and prints its table.
# Usage: experiments/layer_bins_study.sh KITTI_TRAJECTORIES_DIR DEV_ROOT
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/measurement_env.sh"
[[ $# -eq 2 ]] || measurement_env
measurement_env "$1" "$2" 04
[[ -d sim-07/sequences/07 ]] || { echo "$0: $root/sim-07: expected experiments/edges_development.sh's worlds, found none" >&2; exit 1; }
models=(--laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt")
runs=()
both() {  # SEQ NAME: the fusion model over SEQ at --min-laser-bins 1 and at the default
    "$f" run "$w/fusion-v1-fusion.fwt" "$1" --out "$2-min1" "${models[@]}" --min-laser-bins 1 > /dev/null 2>&1
    "$f" run "$w/fusion-v1-fusion.fwt" "$1" --out "$2-mindefault" "${models[@]}" > /dev/null 2>&1
    runs+=("$2-min1" "$2-mindefault")
}
for keep in 1 0.3 0.1 0.07 0.05 0.03 0.01 0.003; do
    seq=sim-07/sequences/07
    if [[ $keep != 1 ]]; then
        [[ -d thin-$keep ]] || py damage_scans.py thin sim-07 07 "thin-$keep" --keep "$keep" --seed 2 > /dev/null
        seq=thin-$keep/sequences/07
    fi
    both "$seq" "bins-07-keep$keep"
done
"$f" run "$w/fusion-v1-camera.fwt" sim-07/sequences/07 --out bins-07-camera > /dev/null 2>&1
runs+=(bins-07-camera)
[[ -f val-04-fast.txt ]] || py speed_up_trajectory.py "$trajectories/04.txt" 1.65 > val-04-fast.txt
for v in 0 1; do
    [[ -d val-04-fast-w$v ]] || "$f" sim --out "val-04-fast-w$v" --sequence 4 --seed "$((5304 + 100 * v))" --poses val-04-fast.txt \
        --rings 1 --camera network --noise 0 --threads 2 --quiet > /dev/null
    both "val-04-fast-w$v/sequences/04" "bins-val04fast-w$v"
done
/usr/bin/python3 - "${runs[@]}" <<'PY'
import csv, json, math, sys
out = {}
for run in sys.argv[1:]:
    rows = list(csv.DictReader(open(run + "/frames.csv")))
    bins = sorted(int(r["laser_bins"]) for r in rows)
    status = {}
    for r in rows:
        status[r["status"]] = status.get(r["status"], 0) + 1
    official = json.load(open(run + "/summary.json"))["metrics"]["official"]
    out[run] = {"bins_min": bins[0], "bins_p50": bins[len(bins) // 2],
                "mean_abs_delta_d_error_m": sum(abs(float(r["delta_d"]) - float(r["delta_d_gt"])) for r in rows) / len(rows),
                "t_rel_percent": official["t_rel_percent"] if official["segments"] else None, "frames_by_status": status}
json.dump(out, open("layer_bins_study.json", "w"), indent=2)
print("| run | layer bins min / p50 | mean \\|Δd error\\| m | t_rel % | frames by status |")
print("|---|---|---|---|---|")
for run, r in out.items():
    st = ", ".join(f"{k} {v}" for k, v in sorted(r["frames_by_status"].items()))
    t = "" if r["t_rel_percent"] is None else f"{r['t_rel_percent']:.2f}"
    print(f"| {run} | {r['bins_min']} / {r['bins_p50']} | {r['mean_abs_delta_d_error_m']:.3f} | {t} | {st} |")
PY
