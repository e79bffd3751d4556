#!/usr/bin/env bash
# Paper heads against wide heads on the validation worlds (model selection: never a test or
# development sequence). For each weights folder (fusion-v1-{fusion,laser,camera}.fwt), the Odometer's
# default (fusion with both fallbacks and ICP refinement), the fusion network alone (--refine none)
# and the laser network alone (and, once, the two scan-matching baselines: ICP and gated ICP) over:
#   city     val-04, val-06, val-drive, val-highway (a city window despite its name; within the paper's heads)
#   fast     val-04-fast-w0/w1 (up to 2.69 m/frame) and val-04-faster-w0/w1 (3.5 m/frame, beyond the
#            paper's 2.7 m head)
#   turns    val-turns (the turns style: sharp corners and U-turns)
#   relief   val-relief-w0/w1 (a procedural highway window at 1.5x with a road relief), with
#            FUSION_WIDE_RELIEF=on only (the val part's newer worlds)
# by tools/evaluate_validation.sh (OUT/NAME/), then tools/edge_report.py at the paper's edges (2.7 m,
# 5.6°) over every run (OUT/NAME/edges.json), experiments/wide_heads_table.py over both into
# OUT/wide_heads_validation.json, and experiments/distance_bias.py over every set's network-alone and
# default runs into OUT/distance_bias_wide.json (what docs/results.md's tables read). About 1 min per
# weights set on 2 cores.
# Usage: experiments/wide_heads_validation.sh DATA_ROOT OUT NAME=WEIGHTS_DIR [NAME=WEIGHTS_DIR ...]
#   DATA_ROOT as given to tools/make_kitti_split.sh (its val part)
#   FUSION_WIDE_RINGS (1): 16 runs the val16 part's worlds instead (the same worlds with 16 rings)
#   FUSION_WIDE_MORE_TURNS (off): on adds the group more_turns, the valturns part's four turns drives
#   (16 rings only: with FUSION_WIDE_RINGS=16); only runs that group alone
#   FUSION_WIDE_MODELS, FUSION_WIDE_BASELINES: other rows of tools/evaluate_validation.sh (e.g.
#   fusion_terrain_free, icp_gated_terrain_free: the refinement and the baselines on the terrain-free layer)
set -euo pipefail
if [[ $# -lt 3 ]]; then
    echo "usage: $0 DATA_ROOT OUT NAME=WEIGHTS_DIR [NAME=WEIGHTS_DIR ...]" >&2
    exit 2
fi
data=$(realpath -m -- "$1")
out=$(realpath -m -- "$2")
shift 2
sets=()
for spec in "$@"; do
    [[ $spec == *=* ]] || { echo "$0: $spec: expected NAME=WEIGHTS_DIR" >&2; exit 2; }
    [[ ${spec%%=*} != *,* ]] || { echo "$0: $spec: expected a NAME without a comma (distance_bias.py separates runs by commas)" >&2; exit 2; }
    sets+=("${spec%%=*}=$(realpath -m -- "${spec#*=}")")
done
cd "$(dirname "${BASH_SOURCE[0]}")/.."
names="val-04 val-06 val-drive val-highway val-04-fast-w0 val-04-fast-w1 val-04-faster-w0 val-04-faster-w1 val-turns"
groups="city fast turns"
case ${FUSION_WIDE_RELIEF:-off} in
    off) ;;
    on) names="$names val-relief-w0 val-relief-w1" groups="$groups relief" ;;
    *) echo "$0: FUSION_WIDE_RELIEF: expected on or off, found '$FUSION_WIDE_RELIEF'" >&2; exit 2 ;;
esac
case ${FUSION_WIDE_MORE_TURNS:-off} in
    off) ;;
    on) names="$names val-turns-w1 val-turns-w2 val-turns-w3 val-turns-w4" groups="$groups more_turns" ;;
    only) names="val-turns-w1 val-turns-w2 val-turns-w3 val-turns-w4" groups="more_turns" ;;
    *) echo "$0: FUSION_WIDE_MORE_TURNS: expected on, only or off, found '$FUSION_WIDE_MORE_TURNS'" >&2; exit 2 ;;
esac
case ${FUSION_WIDE_RINGS:-1} in
    1) prefix=val- ;;
    16) prefix=val16- names=${names//val-/val16-} ;;
    *) echo "$0: FUSION_WIDE_RINGS: expected 1 or 16, found '$FUSION_WIDE_RINGS'" >&2; exit 2 ;;
esac
models=${FUSION_WIDE_MODELS:-fusion fusion_unrefined laser_unrefined}
baselines=${FUSION_WIDE_BASELINES:-icp icp_gated}   # scan matching does not depend on the weights: the first set only
args=() bias=() first=1
group() { local IFS=,; echo "$*"; }
for spec in "${sets[@]}"; do
    name=${spec%%=*} dir=${spec#*=}
    run_models=$models
    [[ $first == 1 ]] && run_models="$models $baselines"
    first=0
    FUSION_VAL_MODELS=$run_models FUSION_VAL_NAMES=$names tools/evaluate_validation.sh "$dir" "$data" "$out/$name" > /dev/null
    runs=()
    for m in $run_models; do for n in $names; do runs+=("$out/$name/$m/$n"); done; done
    PYTHONPATH=tools python3 tools/edge_report.py "${runs[@]}" --translation-top 2.7 --rotation-edge-deg 5.6 \
        --json "$out/$name/edges.json" > /dev/null
    args+=("$name=$out/$name")
    [[ " $models " == *" fusion_unrefined "* && " $models " == *" fusion "* ]] &&
        bias+=("$name, network alone=$(group "$out/$name"/fusion_unrefined/$prefix*/)" "$name, default=$(group "$out/$name"/fusion/$prefix*/)")
done
PYTHONPATH=tools python3 experiments/wide_heads_table.py "${args[@]}" --models $models --baselines $baselines \
    --groups $groups --prefix $prefix --json "$out/wide_heads_validation.json"
[[ ${#bias[@]} -eq 0 ]] || PYTHONPATH=tools python3 experiments/distance_bias.py "${bias[@]}" --json "$out/distance_bias_wide.json"
