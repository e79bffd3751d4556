#!/usr/bin/env bash
# The edges-of-the-domain measurements of docs/embedding.md on development worlds
# (the test part's seeds, a development set; never the holdout part of make_kitti_split.sh):
#   01-fast     KITTI 01 driven 1.5x faster (tools/speed_up_trajectory.py), first 400 frames, seed 7001
#   turns-fast  a 1500-frame `fusion sim --drive turns` drive (seed 7900) driven 2x faster, seed 7901
#   07          KITTI 07's first 400 frames, seed 7007
#   07-drop5    the same with every 5th frame dropped (tools/drop_frames.py --every 5)
#   07-damaged  the same with 10 scans glitched (one return at 1e6 times its range) and 5 in
#               millimetres (experiments/damage_scans.py make --seed 1), reported into damaged_development_{base,run}.json
# network-size images, 16 rings, no camera noise; then `fusion run` of the shipped fusion model
# (default: both fallbacks, ICP refinement; "alone": --refine none), of ICP (plain; "icpgated":
# --icp-gate, the strong baseline; "icpgated-allrings": the same on every ring), and, with
# FUSION_BASE_BIN (a `fusion` built at another commit), of that build's default ("base"), and
# tools/edge_report.py over all of them into OUT_ROOT/edges_development.json (at the paper's edges)
# and over this build's runs into OUT_ROOT/edges_development_shipped.json (at the shipped files' edges,
# 4.0 m and 10°). Without FUSION_BASE_BIN
# the base runs of an earlier call in OUT_ROOT are reported again (they do not depend on this build).
# With FUSION_PAPER_WEIGHTS (a folder of paper-head files: tools/train_shipped.sh's RUNS_DIR/paper)
# this build also runs those ("paper": default and alone), for the edges of the paper's heads.
# About 3 min of generation and 2 min of runs on 2 cores.
# Usage: experiments/edges_development.sh KITTI_TRAJECTORIES_DIR OUT_ROOT
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/measurement_env.sh"
[[ $# -eq 2 ]] || measurement_env
measurement_env "$1" "$2" 01 07
if [[ ! -d sim-07-drop5 ]]; then
    py speed_up_trajectory.py "$trajectories/01.txt" 1.5 > 01-fast-all.txt
    head -n 400 01-fast-all.txt > 01-fast.txt
    head -n 400 "$trajectories/07.txt" > 07-head.txt
    rm -rf sim-turns-poses
    "$f" sim --out sim-turns-poses --sequence 72 --seed 7900 --frames 1500 --drive turns --count 1 --camera none --rings 1 --quiet > /dev/null
    py speed_up_trajectory.py sim-turns-poses/poses/72.txt 2 > turns-fast.txt
    for spec in "01-fast 01 7001 01-fast.txt" "07 07 7007 07-head.txt" "turns-fast 72 7901 turns-fast.txt"; do
        set -- $spec
        rm -rf "sim-$1"
        "$f" sim --out "sim-$1" --sequence "$((10#$2))" --seed "$3" --poses "$4" --rings 16 --camera network --noise 0 --threads 2 --quiet > /dev/null
    done
    py drop_frames.py sim-07 07 sim-07-drop5 --every 5
fi
[[ -d sim-07-damaged ]] || py damage_scans.py make sim-07 07 sim-07-damaged --glitch 10 --millimetres 5 --seed 1
runs=()
for s in 01-fast turns-fast 07 07-drop5; do
    seq=$(ls -d sim-$s/sequences/*)
    if [[ -n ${FUSION_BASE_BIN:-} ]]; then
        "$FUSION_BASE_BIN" run "$w/fusion-v1-fusion.fwt" "$seq" --out "base-$s-fusion" \
            --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" > /dev/null 2>&1
        runs+=("base-$s-fusion")
    elif [[ -f base-$s-fusion/frames.csv ]]; then
        runs+=("base-$s-fusion")
    fi
    if [[ -n ${FUSION_PAPER_WEIGHTS:-} ]]; then   # the paper-head files, by this build
        p=$(realpath -m -- "$FUSION_PAPER_WEIGHTS")
        "$f" run "$p/fusion-v1-fusion.fwt" "$seq" --out "paper-$s-fusion" \
            --laser-fallback "$p/fusion-v1-laser.fwt" --camera-fallback "$p/fusion-v1-camera.fwt" > /dev/null 2>&1
        "$f" run "$p/fusion-v1-fusion.fwt" "$seq" --out "paper-$s-alone" --refine none > /dev/null 2>&1
        runs+=("paper-$s-fusion" "paper-$s-alone")
    fi
    "$f" run "$w/fusion-v1-fusion.fwt" "$seq" --out "run-$s-fusion" \
        --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" > /dev/null 2>&1
    "$f" run "$w/fusion-v1-fusion.fwt" "$seq" --out "run-$s-alone" --refine none > /dev/null 2>&1
    "$f" run icp "$seq" --out "run-$s-icp" > /dev/null 2>&1
    "$f" run icp "$seq" --out "run-$s-icpgated" --icp-gate > /dev/null 2>&1
    "$f" run icp "$seq" --out "run-$s-icpgated-allrings" --icp-gate --icp-scan all-rings > /dev/null 2>&1
    runs+=("run-$s-fusion" "run-$s-alone" "run-$s-icp" "run-$s-icpgated" "run-$s-icpgated-allrings")
done
for kind in base run; do
    [[ $kind == base && -z ${FUSION_BASE_BIN:-} ]] && continue
    bin=$f
    [[ $kind == base ]] && bin=$FUSION_BASE_BIN
    "$bin" run "$w/fusion-v1-fusion.fwt" sim-07-damaged/sequences/07 --out "$kind-07-damaged-fusion" \
        --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" > /dev/null 2>&1
    py damage_scans.py report "$kind-07-damaged-fusion" sim-07-damaged/damage.json --json "damaged_development_$kind.json"
done
# At the paper's edges (2.7 m, 5.6°) for every run, and at the shipped files' (4.0 m, 10°) for this
# build's runs of them.
py edge_report.py "${runs[@]}" --translation-top 2.7 --rotation-edge-deg 5.6 --json edges_development.json
shipped=()
for r in "${runs[@]}"; do [[ $r == run-* ]] && shipped+=("$r"); done
py edge_report.py "${shipped[@]}" --translation-top 4.0 --rotation-edge-deg 10 --json edges_development_shipped.json
py edge_report.py --markdown edges_development.json
py edge_report.py --markdown edges_development_shipped.json
