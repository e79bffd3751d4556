#!/usr/bin/env bash
# docs/results.md's development and held-out tables: the shipped models and the scan-matching
# baselines on the test worlds of tools/make_kitti_split.sh (FUSION_EVAL_SPLIT=test, the default: 01,
# 07, 10 whole, each in FUSION_TEST_WORLDS worlds no training saw; a development set), on its first
# held-out worlds (FUSION_EVAL_SPLIT=holdout: the same three and 01-fast, 01 driven 1.5x faster;
# read once, a development set since) or on its second held-out worlds (FUSION_EVAL_SPLIT=fresh: the
# same design in new worlds; read once with the shipped files, a development set since) or on its
# third (FUSION_EVAL_SPLIT=blind: new worlds again; read once, a development set since) or on its
# fourth (FUSION_EVAL_SPLIT=sealed: new worlds again; read once, a development set since) or on its
# fifth (FUSION_EVAL_SPLIT=unseen: new worlds again; read once, a development set since) or on its
# sixth (FUSION_EVAL_SPLIT=untouched: new worlds again; read once, a development set since) or on its
# seventh (FUSION_EVAL_SPLIT=pristine: new worlds again; read once) or on its eighth
# (FUSION_EVAL_SPLIT=unopened: new worlds again, defined before any run on them; read once) or on
# its ninth (FUSION_EVAL_SPLIT=unvisited: new worlds again, defined before any run on them; read
# once), scored by `fusion eval`; the 2D
# oracle of the same ground truth beside them.
#   OUT/<model>/<seq>-w<W>/   `fusion run` outputs (poses.txt, frames.csv, summary.json)
#   OUT/eval_<model>_w<W>.json `fusion eval --json` over the three sequences of world W
#   OUT/development.json      every model's figures per sequence and world (tools/collect_runs.py; holdout.json)
#   OUT/results.md            its table (fusionpy.doc_tables.runs: mean and range over the worlds)
#   OUT/plots/                the figures (tools/plot.py) of world 0
# Models: fusion (with the laser and camera models as fallbacks: on 01 the laser layer sees too
# little on some frames), the same in bf16 (where the CPU has AVX512_BF16) and in int8 (where the
# weight files are calibrated: export_weights.py --calibrate), laser, camera, icp; fusion and laser
# run as the Odometer does by default (ICP refinement, scan_refinement.hpp), and again without it
# (fusion_unrefined, laser_unrefined: --refine none, the networks' own motion); every one of them
# reads the terrain-free layers where there is terrain (the default, OdometerConfig::network_scan),
# and fusion_layer, fusion_unrefined_layer, laser_unrefined_layer read the layer (--network-scan
# layer; the first with --refine-scan layer too), and
# fusion_no_fallback is the default without the refinement's layer fallback (--refine-fallback off:
# the default before), fusion_no_deskew the default without ICP's de-skewing (--deskew off: the
# default before). ICP de-skews its scans by default (IcpOptions::deskew); of the baselines only
# icp_gated_terrain_free does, the rule of docs/results.md's "De-skewing the scans" having chosen it
# for that one: icp, icp_gated and icp_terrain_free run with --deskew off, as they were.
# Usage: tools/evaluate_shipped.sh WEIGHTS_DIR DATA_ROOT OUT
#   FUSION_EVAL_MODELS: the rows to (re)run (default all of them); the table is made of every row
#   whose eval_<model>_w<W>.json is in OUT, so rows of an earlier run with the same weights stay.
#   FUSION_EVAL_SPLIT: test (default), holdout, fresh, blind, sealed, unseen, untouched, pristine, unopened or unvisited (the result file is
#   then OUT/<split>.json).
set -euo pipefail
if [[ $# -ne 3 ]]; then
    echo "usage: $0 WEIGHTS_DIR DATA_ROOT OUT   (e.g. weights data out/results)" >&2
    exit 2
fi
w=$(realpath -m -- "$1")       # paths are the caller's, resolved before the cd below
data=$(realpath -m -- "$2")
out=$(realpath -m -- "$3")
cd "$(dirname "${BASH_SOURCE[0]}")/.."
fusion=${FUSION_BIN:-build/tools/fusion}
worlds=${FUSION_TEST_WORLDS:-2}
mkdir -p "$out"
models=(fusion fusion_unrefined laser laser_unrefined camera icp icp_gated icp_terrain_free icp_gated_terrain_free
        fusion_layer fusion_unrefined_layer laser_unrefined_layer fusion_no_fallback fusion_no_deskew)
info=$("$fusion" info "$w/fusion-v1-fusion.fwt")
grep -q "bf16 precision (AVX512_BF16): available" <<< "$info" && models+=(fusion_bf16)
grep -q "int8 precision: [a-z0-9]* kernels; this file is calibrated" <<< "$info" && models+=(fusion_int8)
table=("${models[@]}")
[[ -n ${FUSION_EVAL_MODELS:-} ]] && models=($FUSION_EVAL_MODELS)
split=${FUSION_EVAL_SPLIT:-test}
case $split in
    test) names="01 07 10" result=development ;;
    holdout) names="01 07 10 01-fast" result=holdout ;;
    fresh) names="01 07 10 01-fast" result=fresh ;;
    blind) names="01 07 10 01-fast" result=blind ;;
    sealed) names="01 07 10 01-fast" result=sealed ;;
    unseen) names="01 07 10 01-fast" result=unseen ;;
    untouched) names="01 07 10 01-fast" result=untouched ;;
    pristine) names="01 07 10 01-fast" result=pristine ;;
    unopened) names="01 07 10 01-fast" result=unopened ;;
    unvisited) names="01 07 10 01-fast" result=unvisited ;;
    *) echo "$0: FUSION_EVAL_SPLIT: expected test, holdout, fresh, blind, sealed, unseen, untouched, pristine, unopened or unvisited, found '$split'" >&2; exit 2 ;;
esac
# NAME is a KITTI sequence, or one with a suffix (01-fast: KITTI 01's trajectory sped up): its
# folder is $split-NAME-wW, its sequence and ground truth are the KITTI number's.
sequence() { echo "$data/sim/$split-$1-w$2/sequences/${1%%-*}"; }   # NAME WORLD
truth() { echo "$data/sim/$split-$1-w$2/poses/${1%%-*}.txt"; }
poses() {   # the ground truth under NAME.txt: `fusion eval` names a sequence after its file
    if [[ $1 == *-* ]]; then
        mkdir -p "$out/truth/w$2" && cp "$(truth "$1" "$2")" "$out/truth/w$2/$1.txt" && echo "$out/truth/w$2/$1.txt"
    else
        truth "$1" "$2"
    fi
}
for ((k = 0; k < worlds; k++)); do
    for s in $names; do
        [[ -d "$(sequence $s $k)" ]] || { echo "$0: $(sequence $s $k): expected a $split sequence of tools/make_kitti_split.sh, found nothing" >&2; exit 1; }
    done
done
for m in "${models[@]}"; do
    for ((k = 0; k < worlds; k++)); do
        pairs=()
        for s in $names; do
            seq=$(sequence $s $k)
            run="$out/$m/$s-w$k"
            mkdir -p "$out/$m"
            case $m in
                fusion)      "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                fusion_bf16) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --precision bf16 \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                fusion_int8) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --precision int8 \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                fusion_unrefined) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine none \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                laser|camera) "$fusion" run "$w/fusion-v1-$m.fwt" "$seq" --out "$run" ;;
                laser_unrefined) "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --refine none ;;
                fusion_layer) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --network-scan layer --refine-scan layer \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                fusion_no_fallback) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine-fallback off \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                fusion_no_deskew) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --deskew off \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                fusion_unrefined_layer) "$fusion" run "$w/fusion-v1-fusion.fwt" "$seq" --out "$run" --refine none --network-scan layer \
                                 --laser-fallback "$w/fusion-v1-laser.fwt" --camera-fallback "$w/fusion-v1-camera.fwt" ;;
                laser_unrefined_layer) "$fusion" run "$w/fusion-v1-laser.fwt" "$seq" --out "$run" --refine none --network-scan layer ;;
                icp)         "$fusion" run icp "$seq" --out "$run" --deskew off ;;
                icp_gated)   "$fusion" run icp "$seq" --out "$run" --icp-gate --deskew off ;;
                icp_terrain_free) "$fusion" run icp "$seq" --out "$run" --icp-scan terrain-free --deskew off ;;
                icp_gated_terrain_free) "$fusion" run icp "$seq" --out "$run" --icp-gate --icp-scan terrain-free ;;
                *) echo "$0: FUSION_EVAL_MODELS: expected fusion, fusion_unrefined, laser, laser_unrefined, fusion_layer, fusion_unrefined_layer, laser_unrefined_layer, fusion_no_fallback, fusion_no_deskew, camera, icp, icp_gated, icp_terrain_free, icp_gated_terrain_free, fusion_bf16 or fusion_int8, found '$m'" >&2; exit 2 ;;
            esac > "$run.log" 2>&1 || { cat "$run.log"; exit 1; }
            echo "$m $s-w$k: $(tail -n 4 "$run.log" | head -n 1)"
            pairs+=("$(poses $s $k)" "$run/poses.txt")
        done
        "$fusion" eval "${pairs[@]}" --json > "$out/eval_${m}_w$k.json"
    done
done
rows=()
for m in "${table[@]}"; do [[ -f "$out/eval_${m}_w0.json" ]] && rows+=("$m"); done
# The result file of docs/results.md's development tables (docs/results/development.json is a copy;
# then tools/render_docs.py), and its table in OUT/results.md.
collected=()
for m in "${rows[@]}"; do
    for ((k = 0; k < worlds; k++)); do collected+=("$m=$out/eval_${m}_w$k.json"); done
done
command="tools/evaluate_shipped.sh weights DATA_ROOT OUT"
[[ $split == test ]] || command="FUSION_EVAL_SPLIT=$split $command"
/usr/bin/python3 tools/collect_runs.py "$out/$result.json" --command "$command" "${collected[@]}"
(cd tools && /usr/bin/python3 -c 'import json, sys; from fusionpy import doc_tables; print(doc_tables.runs(json.load(open(sys.argv[1]))))' \
    "$out/$result.json") | tee "$out/results.md"

# Kernel paths: the fusion model on 07 (world 0) again on the AVX2 path, against the default path
# (only when this run made the default path's frames: FUSION_EVAL_MODELS may leave fusion out).
if [[ -f "$out/fusion/07-w0/frames.csv" ]]; then
FUSION_ISA=avx2 "$fusion" run "$w/fusion-v1-fusion.fwt" "$(sequence 07 0)" --out "$out/fusion_avx2/07-w0" \
    > "$out/fusion_avx2_07.log" 2>&1 || { cat "$out/fusion_avx2_07.log"; exit 1; }
/usr/bin/python3 - "$out/fusion/07-w0/frames.csv" "$out/fusion_avx2/07-w0/frames.csv" <<'PY' | tee "$out/isa_difference.txt"
import csv, math, sys
a, b = ([r for r in csv.DictReader(open(p))] for p in sys.argv[1:3])
for col, unit, scale in (("delta_d", "m", 1.0), ("delta_theta", "deg", 180 / math.pi),
                         ("delta_d_hard", "m", 1.0), ("delta_theta_hard", "deg", 180 / math.pi)):
    d = [abs(float(x[col]) - float(y[col])) * scale for x, y in zip(a, b)]
    print(f"{col}: max |default path - avx2| = {max(d):.3g} {unit}, frames differing: {sum(v > 0 for v in d)} of {len(d)}")
PY
"$fusion" eval "$(poses 07 0)" "$out/fusion_avx2/07-w0/poses.txt" | tail -n 2
else
  echo "kernel paths: no fusion run in $out, so no AVX2 comparison"
fi
# The figures of world 0, of the runs there are (FUSION_EVAL_MODELS may have run only some).
plot_runs() {  # SEQ MODEL... -> NAME=DIR for each model run on SEQ in world 0
    local s=$1 m
    shift
    # An if, not `[[ ]] &&`: a last model without a run must not make the function fail (set -e).
    for m in "$@"; do if [[ -f "$out/$m/$s-w0/poses.txt" ]]; then echo "$m=$out/$m/$s-w0"; fi; done
}
for s in 07 10 01; do
    models_here=(fusion laser camera icp)
    [[ $s == 01 ]] && models_here=(fusion laser icp)
    runs=($(plot_runs "$s" "${models_here[@]}"))
    [[ ${#runs[@]} -gt 0 ]] && /usr/bin/python3 tools/plot.py --gt "$(poses $s 0)" --name "$s" --out-dir "$out/plots" "${runs[@]}"
done
true
